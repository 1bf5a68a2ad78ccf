// Stream throughput on loopback for 1280x960 RGB frames through the real path — tag + wire encode +
// CRC32C + spool (atomic write) + uplink send + receive + check + dataset write (PNG + durable tag
// line) + ack — next to raw TCP loopback throughput measured by the same program. Prints one JSON
// object. Usage: bench_stream [--frames N] [--width W] [--height H] [--dir DIR]
#include <asio.hpp>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <random>
#include <thread>

#include "common/crc32c.h"
#include "common/image_io.h"
#include "common/log.h"
#include "common/rig_config.h"
#include "common/json_reader.h"
#include "common/wire.h"
#include "firmware/session.h"
#include "firmware/spool.h"
#include "firmware/uplink.h"
#include "host/receive/receiver.h"

namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// A frame that compresses like a photograph, not like noise or a flat colour: smooth shading,
// texture and sensor noise.
std::vector<std::uint8_t> MakeFrame(int w, int h, int index) {
  std::vector<std::uint8_t> px(static_cast<std::size_t>(w) * h * 3);
  std::mt19937 rng(index);
  std::normal_distribution<float> noise(0.f, 1.2f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const float v = 100 + 60 * std::sin(0.01f * x + 0.7f * c + 0.05f * index) *
                                  std::cos(0.013f * y) +
                        20 * ((x / 16 + y / 16) % 2) + noise(rng);
        px[(static_cast<std::size_t>(y) * w + x) * 3 + c] =
            static_cast<std::uint8_t>(std::clamp(v, 0.f, 255.f));
      }
  return px;
}

// Raw TCP: one thread writes `total` bytes in frame-sized writes, the other reads and discards.
double RawTcpMBps(std::size_t frame_bytes, int frames) {
  asio::io_context io;
  asio::ip::tcp::acceptor acc(io, {asio::ip::make_address("127.0.0.1"), 0});
  const auto port = acc.local_endpoint().port();
  std::vector<std::uint8_t> out(frame_bytes, 0x5a);
  std::thread reader([&] {
    asio::ip::tcp::socket s(io);
    acc.accept(s);
    std::vector<std::uint8_t> buf(1 << 20);
    asio::error_code ec;
    while (!ec) s.read_some(asio::buffer(buf), ec);
  });
  asio::ip::tcp::socket s(io);
  s.connect({asio::ip::make_address("127.0.0.1"), port});
  const auto t0 = Clock::now();
  for (int i = 0; i < frames; ++i) asio::write(s, asio::buffer(out));
  s.shutdown(asio::ip::tcp::socket::shutdown_send);
  reader.join();
  const auto t1 = Clock::now();
  return frame_bytes * static_cast<double>(frames) / 1e6 / Seconds(t0, t1);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Stream throughput: rig spool -> uplink -> receiver -> dataset, vs raw TCP"};
  int frames = 40, width = 1280, height = 960;
  std::string dir = (std::filesystem::temp_directory_path() / "eigenrig-bench-stream").string();
  app.add_option("--frames", frames, "frames to stream")->check(CLI::Range(1, 100000));
  app.add_option("--width", width, "frame width")->check(CLI::Range(16, 8192));
  app.add_option("--height", height, "frame height")->check(CLI::Range(16, 8192));
  app.add_option("--dir", dir, "scratch folder (removed first)");
  CLI11_PARSE(app, argc, argv);
  er::SetLogLevels("warn");

  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::size_t frame_bytes = static_cast<std::size_t>(width) * height * 3;
  std::vector<std::vector<std::uint8_t>> images;
  for (int i = 0; i < 4; ++i) images.push_back(MakeFrame(width, height, i));

  // 1. Raw loopback TCP, same frame size and count.
  const double raw = RawTcpMBps(frame_bytes, frames);

  // 2. The pieces alone, to see where the time goes.
  auto t0 = Clock::now();
  std::uint32_t sink = 0;
  for (int i = 0; i < frames; ++i) {
    const auto& img = images[i % images.size()];
    auto prefix = er::EncodePrefix(er::MessageType::kFrame, "{\"session_id\":\"s\",\"seq\":1}", img);
    sink ^= prefix[24] ^ er::Crc32c(0, img.data(), img.size());
  }
  const double encode_crc = frame_bytes * double(frames) / 1e6 / Seconds(t0, Clock::now());
  er::RgbImage rgb{width, height, images[0]};
  t0 = Clock::now();
  std::size_t png_bytes = 0;
  const int png_frames = std::min(frames, 8);
  for (int i = 0; i < png_frames; ++i) png_bytes = er::EncodePng(rgb).size();
  const double png = frame_bytes * double(png_frames) / 1e6 / Seconds(t0, Clock::now());

  // 3. The real path.
  er::ReceiverOptions ro;
  ro.listen = "127.0.0.1:0";
  ro.out_dir = dir + "/datasets";
  ro.once = true;
  ro.progress_every = 1 << 30;
  er::Receiver receiver(ro);
  std::thread server([&] {
    er::Status s = receiver.Run();
    if (!s.ok()) std::cerr << "receiver: " << s.ToString() << "\n";
  });
  while (receiver.BoundPort() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));

  er::SpoolOptions so;
  so.dir = dir + "/spool";
  so.min_free_bytes = 256ull << 20;
  std::unique_ptr<er::Spool> spool;
  if (er::Status s = er::Spool::Open(so, spool); !s.ok()) {
    std::cerr << s.ToString() << "\n";
    return 1;
  }
  er::RigConfig config;
  nlohmann::json cj;
  if (er::Status s = er::ReadJsonFile(std::string(ER_SOURCE_DIR) + "/rig-config/sim.json", cj);
      !s.ok() || !er::ParseRigConfig(cj, config, "sim.json").ok()) {
    std::cerr << "cannot load rig-config/sim.json\n";
    return 1;
  }
  er::UplinkOptions uo = er::UplinkOptions::FromConfig(config.uplink);
  uo.port = receiver.BoundPort();
  er::Uplink uplink(*spool, uo);
  if (er::Status s = uplink.Start(); !s.ok()) {
    std::cerr << s.ToString() << "\n";
    return 1;
  }
  er::SessionRecorder rec(*spool, [&] { uplink.Notify(); });
  er::ProfileConfig profile;
  profile.passes.push_back({"colour", frames, 3.0, 0.0, {0}});

  t0 = Clock::now();
  bool ok = rec.Begin(config, "bench", profile).ok();
  for (int i = 0; i < frames && ok; ++i) {
    er::FrameTag tag;
    tag.pass = er::Pass::kColour;
    tag.light_id = 0;
    tag.step_index = i;
    tag.commanded_angle_deg = tag.measured_angle_deg = 3.0 * i;
    tag.device = "bench";
    tag.pixel_format = "RGB24";
    tag.width = width;
    tag.height = height;
    ok = rec.AddFrame(tag, images[i % images.size()]).ok();
  }
  ok = ok && rec.End("complete", "").ok();
  const auto t_spooled = Clock::now();
  ok = ok && uplink.WaitDrained(600000);
  server.join();
  const auto t1 = Clock::now();
  uplink.Stop();
  if (!ok) {
    std::cerr << "the stream did not complete\n";
    return 1;
  }
  const double stream = frame_bytes * double(frames) / 1e6 / Seconds(t0, t1);
  const auto stats = receiver.Stats();

  nlohmann::json out = {
      {"frame", {{"width", width}, {"height", height}, {"bytes", frame_bytes}}},
      {"frames", frames},
      {"raw_tcp_loopback_MBps", raw},
      {"stream_end_to_end_MBps", stream},
      {"stream_frames_per_s", frames / Seconds(t0, t1)},
      {"ratio_stream_vs_raw_tcp", stream / raw},
      {"parts",
       {{"encode_and_crc32c_MBps", encode_crc},
        {"png_encode_MBps", png},
        {"png_bytes_per_frame", png_bytes},
        {"spool_write_seconds", Seconds(t0, t_spooled)}}},
      {"receiver", {{"frames", stats.frames}, {"duplicates", stats.duplicates}}},
      {"note", "end to end = tag, encode, CRC32C, atomic spool write (fsync), TCP, decode, CRC check, "
               "PNG encode, atomic file write (fsync), durable tag line, ack, spool delete"}};
  std::cout << out.dump(2) << std::endl;
  std::filesystem::remove_all(dir);
  return sink == 0xFFFFFFFF ? 2 : 0;  // keeps the encode loop from being optimised away
}

// The whole skeleton end to end: a simulated rig on the virtual clock runs the default profile
// (12 range scans, 120 colour frames), its uplink streams over real loopback TCP to a Receiver,
// and the dataset that lands is checked against its tags and the simulated ground truth.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <thread>

#include "common/dataset.h"
#include "common/json_reader.h"
#include "common/poses.h"
#include "common/rig_config.h"
#include "tests/support/small_sim_json.h"
#include "drop_proxy.h"
#include "firmware/sequencer.h"
#include "firmware/spool.h"
#include "firmware/uplink.h"
#include "hal/rig_devices.h"
#include "hal/sim/sim_world.h"
#include "host/receive/receiver.h"

namespace er {
namespace {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "er-it-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// rig-config/sim.json at a quarter of the pixels (the code path is the same; the test is faster).
nlohmann::json TestConfig(const std::string& spool) {
  nlohmann::json j = test::SimRigJson();
  test::ScaleCameraJson(j, 320, 240);
  j["sim"]["supersample"] = 1;
  // sim.json gives the demo rig a real rig's errors (backlash, run-out, calibration off); this
  // test is about the capture path, so it runs on perfect mechanics (the errors have own tests).
  j["sim"]["backlash_deg"] = 0.0;
  j["sim"]["eccentricity_deg"] = 0.0;
  j["sim"].erase("true_cam_from_table");
  j["uplink"]["spool_dir"] = spool;
  j["uplink"]["reconnect_ms"] = 20.0;
  return j;
}

struct Capture {
  std::string dir;
  ScanResult scan;
  ReceiverStats receiver;
  int proxy_connections = 0;
  bool proxy_dropped = false;
};

// Runs the default profile into a Receiver, optionally through a proxy that drops the first
// connection after `drop_after` frames.
Capture RunScan(const std::string& root, int drop_after) {
  Capture out;
  RigConfig config;
  Status s = ParseRigConfig(TestConfig(root + "/spool"), config, "test");
  EXPECT_TRUE(s.ok()) << s.ToString();

  ReceiverOptions ro;
  ro.listen = "127.0.0.1:0";
  ro.out_dir = root + "/datasets";
  ro.once = true;
  Receiver receiver(ro);
  std::thread server([&] { EXPECT_TRUE(receiver.Run().ok()); });
  while (receiver.BoundPort() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));

  std::unique_ptr<test::DropProxy> proxy;
  std::uint16_t port = receiver.BoundPort();
  if (drop_after > 0) {
    proxy = std::make_unique<test::DropProxy>(receiver.BoundPort(), drop_after);
    port = proxy->port();
  }

  VirtualClock clock;
  hal::RigDevices devices;
  s = hal::OpenRigDevices(config, clock, devices);
  EXPECT_TRUE(s.ok()) << s.ToString();
  std::unique_ptr<Spool> spool;
  SpoolOptions so;
  so.dir = config.uplink.spool_dir;
  so.min_free_bytes = 1 << 20;
  EXPECT_TRUE(Spool::Open(so, spool).ok());

  UplinkOptions uo = UplinkOptions::FromConfig(config.uplink);
  uo.port = port;
  Uplink uplink(*spool, uo);
  EXPECT_TRUE(uplink.Start().ok());
  std::atomic<bool> abort{false};
  Sequencer seq(config, devices, clock, *spool, [&] { uplink.Notify(); }, abort);
  out.scan = seq.Run("default");
  EXPECT_TRUE(uplink.WaitDrained(120000)) << "spool did not drain";
  EXPECT_EQ(spool->PendingCount(), 0u);
  uplink.Stop();
  receiver.Stop();
  server.join();
  out.receiver = receiver.Stats();
  if (proxy) {
    out.proxy_connections = proxy->connections();
    out.proxy_dropped = proxy->dropped();
  }
  out.dir = ro.out_dir + "/" + out.scan.session_id;
  return out;
}

void ExpectCompleteDataset(const Capture& cap) {
  Dataset ds;
  Status s = OpenDataset(cap.dir, ds, true);
  ASSERT_TRUE(s.ok()) << s.ToString();
  for (const auto& p : ds.problems) ADD_FAILURE() << "dataset problem: " << p;
  EXPECT_EQ(ds.summary.status, "complete");

  const auto range = ds.Frames(Pass::kRange);
  const auto colour = ds.Frames(Pass::kColour);
  ASSERT_EQ(range.size(), 12u);
  ASSERT_EQ(colour.size(), 120u);
  // Every frame exactly once: sequence numbers unique and without gaps.
  std::set<std::uint64_t> seqs;
  for (const auto& t : ds.tags) EXPECT_TRUE(seqs.insert(t.seq).second) << "duplicate seq " << t.seq;
  EXPECT_EQ(seqs.size(), 132u);
  EXPECT_EQ(*seqs.rbegin() - *seqs.begin() + 1, 132u) << "gap in frame sequence numbers";

  // The tagged angles are the profile's, and the table got there.
  for (std::size_t i = 0; i < range.size(); ++i) {
    EXPECT_EQ(range[i]->step_index, static_cast<int>(i));
    EXPECT_NEAR(range[i]->commanded_angle_deg, 30.0 * i, 1e-9);
    EXPECT_NEAR(range[i]->measured_angle_deg, 30.0 * i, 0.03);
    EXPECT_TRUE(range[i]->laser_on);
    EXPECT_TRUE(fs::exists(ds.PathOf(*range[i])));
  }
  for (std::size_t i = 0; i < colour.size(); ++i) {
    EXPECT_EQ(colour[i]->step_index, static_cast<int>(i));
    EXPECT_NEAR(colour[i]->commanded_angle_deg, 3.0 * i, 1e-9);
    EXPECT_NEAR(colour[i]->measured_angle_deg, 3.0 * i, 0.03);
    EXPECT_EQ(colour[i]->light_id, 0);
    EXPECT_FALSE(colour[i]->laser_on);
    EXPECT_GE(colour[i]->capture_ns, colour[i]->settled_ns) << "frame exposed before settling";
    EXPECT_EQ(colour[i]->width, 320);
  }

  // Ground truth sits apart and agrees with the tags: the true angle is the measured one.
  PosesFile truth;
  s = ReadPoses(cap.dir + "/ground_truth/poses.json", truth);
  ASSERT_TRUE(s.ok()) << s.ToString();
  ASSERT_EQ(truth.frames.size(), 120u);
  for (std::size_t i = 0; i < truth.frames.size(); ++i) {
    EXPECT_EQ(truth.frames[i].seq, colour[i]->seq);
    EXPECT_NEAR(truth.frames[i].table_angle_deg, colour[i]->measured_angle_deg, 0.01);
  }
  EXPECT_TRUE(fs::exists(cap.dir + "/ground_truth/mesh.ply"));
  EXPECT_TRUE(fs::exists(cap.dir + "/rig-config.json"));
  EXPECT_TRUE(fs::exists(cap.dir + "/calibration.json"));
}

TEST(ScanToDataset, FullSimulatedScanArrivesComplete) {
  TempDir tmp;
  const Capture cap = RunScan(tmp.path(), 0);
  EXPECT_EQ(cap.scan.state, ScanState::kDone) << cap.scan.reason;
  EXPECT_EQ(cap.scan.frames.range, 12);
  EXPECT_EQ(cap.scan.frames.colour, 120);
  EXPECT_EQ(cap.receiver.duplicates, 0u);
  ExpectCompleteDataset(cap);
}

TEST(ScanToDataset, ConnectionDroppedAfterFrame40LosesAndDuplicatesNothing) {
  TempDir tmp;
  const Capture cap = RunScan(tmp.path(), 40);
  EXPECT_EQ(cap.scan.state, ScanState::kDone) << cap.scan.reason;
  EXPECT_TRUE(cap.proxy_dropped) << "the proxy never cut the connection";
  EXPECT_GE(cap.proxy_connections, 2) << "the rig did not reconnect";
  ExpectCompleteDataset(cap);
}

}  // namespace
}  // namespace er

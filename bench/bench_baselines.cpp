// bench_baselines: the image-codec side of scripts/bench-compression, on the object region of a
// capture's colour frames.
//   bench_baselines crop FRAMES_DIR OUT_DIR [SYNTH_DIR]
//     object mask per frame = real pixel above the background level (as host/synth/image_error's
//     object pixels) or covered by the synthesis (SYNTH_DIR, black background); writes the union
//     bounding box of every frame, background set to black, as OUT_DIR/crop/%06d.png, the masks
//     as OUT_DIR/mask/%06d.png, and prints {"frames", "width", "height", "object_pixels"}.
//   bench_baselines jpeg OUT_DIR Q1,Q2,...   JPEG (OpenCV, 4:2:0) of every crop at each quality:
//     prints [{"quality", "bytes", "psnr_db"}] with PSNR over the mask pixels (RGB).
//   bench_baselines psnr OUT_DIR DECODED_DIR [EXT]  PSNR over the mask pixels of decoded frames
//     (%06d.EXT counted from 1 as ffmpeg does, EXT png by default; jpg files are decoded here by
//     OpenCV's libjpeg) against the crops: prints {"psnr_db"}.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace fs = std::filesystem;

namespace {

constexpr int kBackgroundLevel = 12;  // host/synth/image_error.h's default

std::vector<fs::path> Pngs(const fs::path& dir) {
  std::vector<fs::path> v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

std::string Name(std::size_t i, const char* ext = "png") {
  char b[48];
  std::snprintf(b, sizeof b, "%06zu.%s", i, ext);
  return b;
}

struct Psnr {
  double sq = 0;
  std::uint64_t n = 0;
  void Add(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
    for (int y = 0; y < a.rows; ++y)
      for (int x = 0; x < a.cols; ++x)
        if (mask.at<std::uint8_t>(y, x)) {
          const auto pa = a.at<cv::Vec3b>(y, x), pb = b.at<cv::Vec3b>(y, x);
          for (int c = 0; c < 3; ++c) sq += (pa[c] - pb[c]) * double(pa[c] - pb[c]);
          n += 3;
        }
  }
  double Db() const { return n && sq > 0 ? 10 * std::log10(255.0 * 255.0 * n / sq) : 99.0; }
};

int Crop(const fs::path& frames, const fs::path& out, const char* synth) {
  const auto files = Pngs(frames);
  std::vector<cv::Mat> imgs, masks;
  cv::Rect box;
  for (std::size_t i = 0; i < files.size(); ++i) {
    cv::Mat img = cv::imread(files[i].string(), cv::IMREAD_COLOR);
    cv::Mat m;
    cv::Mat maxc;
    cv::Mat ch[3];
    cv::split(img, ch);
    maxc = cv::max(cv::max(ch[0], ch[1]), ch[2]);
    m = maxc > kBackgroundLevel;
    if (synth) {
      cv::Mat s = cv::imread((fs::path(synth) / Name(i)).string(), cv::IMREAD_COLOR);
      if (!s.empty()) {
        cv::Mat sg;
        cv::cvtColor(s, sg, cv::COLOR_BGR2GRAY);
        m |= sg > 0;
      }
    }
    const cv::Rect r = cv::boundingRect(m);
    box = i == 0 ? r : (box | r);
    imgs.push_back(img);
    masks.push_back(m);
  }
  // Even sides for 4:2:0 video.
  box.width += box.width % 2;
  box.height += box.height % 2;
  box &= cv::Rect(0, 0, imgs[0].cols - imgs[0].cols % 2, imgs[0].rows - imgs[0].rows % 2);
  fs::create_directories(out / "crop");
  fs::create_directories(out / "mask");
  std::uint64_t pixels = 0;
  for (std::size_t i = 0; i < imgs.size(); ++i) {
    cv::Mat c = imgs[i](box).clone(), m = masks[i](box).clone();
    c.setTo(cv::Scalar::all(0), ~m);
    pixels += static_cast<std::uint64_t>(cv::countNonZero(m));
    cv::imwrite((out / "crop" / Name(i)).string(), c);
    cv::imwrite((out / "mask" / Name(i)).string(), m);
  }
  std::printf("{\"frames\": %zu, \"width\": %d, \"height\": %d, \"object_pixels\": %llu}\n", imgs.size(),
              box.width, box.height, static_cast<unsigned long long>(pixels));
  return 0;
}

int Jpeg(const fs::path& out, const std::string& qualities) {
  const auto crops = Pngs(out / "crop");
  std::vector<cv::Mat> imgs, masks;
  for (std::size_t i = 0; i < crops.size(); ++i) {
    imgs.push_back(cv::imread(crops[i].string(), cv::IMREAD_COLOR));
    masks.push_back(cv::imread((out / "mask" / Name(i)).string(), cv::IMREAD_GRAYSCALE));
  }
  std::printf("[");
  std::size_t at = 0;
  bool first = true;
  while (at < qualities.size()) {
    const std::size_t comma = std::min(qualities.find(',', at), qualities.size());
    const int q = std::stoi(qualities.substr(at, comma - at));
    at = comma + 1;
    std::uint64_t bytes = 0;
    Psnr p;
    for (std::size_t i = 0; i < imgs.size(); ++i) {
      std::vector<std::uint8_t> buf;
      cv::imencode(".jpg", imgs[i], buf, {cv::IMWRITE_JPEG_QUALITY, q, cv::IMWRITE_JPEG_OPTIMIZE, 1});
      bytes += buf.size();
      p.Add(imgs[i], cv::imdecode(buf, cv::IMREAD_COLOR), masks[i]);
    }
    std::printf("%s{\"quality\": %d, \"bytes\": %llu, \"psnr_db\": %.4f}", first ? "" : ", ", q,
                static_cast<unsigned long long>(bytes), p.Db());
    first = false;
  }
  std::printf("]\n");
  return 0;
}

int PsnrOf(const fs::path& out, const fs::path& decoded, const char* ext) {
  const auto crops = Pngs(out / "crop");
  Psnr p;
  for (std::size_t i = 0; i < crops.size(); ++i) {
    const cv::Mat d = cv::imread((decoded / Name(i + 1, ext)).string(), cv::IMREAD_COLOR);  // ffmpeg counts from 1
    if (d.empty()) {
      std::fprintf(stderr, "bench_baselines: missing decoded frame %zu\n", i + 1);
      return 1;
    }
    p.Add(cv::imread(crops[i].string(), cv::IMREAD_COLOR), d,
          cv::imread((out / "mask" / Name(i)).string(), cv::IMREAD_GRAYSCALE));
  }
  std::printf("{\"psnr_db\": %.4f}\n", p.Db());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "crop" && (argc == 4 || argc == 5)) return Crop(argv[2], argv[3], argc == 5 ? argv[4] : nullptr);
  if (mode == "jpeg" && argc == 4) return Jpeg(argv[2], argv[3]);
  if (mode == "psnr" && (argc == 4 || argc == 5)) {
    const std::string ext = argc == 5 ? argv[4] : "png";
    if (ext != "png" && ext != "jpg") {
      std::fprintf(stderr, "bench_baselines psnr: extension '%s': expected png or jpg\n", ext.c_str());
      return 2;
    }
    return PsnrOf(argv[2], argv[3], ext.c_str());
  }
  std::fprintf(stderr, "usage: bench_baselines crop FRAMES_DIR OUT_DIR [SYNTH_DIR] | jpeg OUT_DIR Q,.. | psnr OUT_DIR "
                       "DECODED_DIR [png|jpg]\n");
  return 2;
}

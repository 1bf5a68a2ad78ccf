#include "hal/v4l2/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "common/log.h"
#include "hal/drivers/pixel_convert.h"
#include "hal/v4l2/v4l2_format.h"

namespace er::hal::v4l2 {
namespace {

auto L() { return Log("v4l2"); }

int Xioctl(int fd, unsigned long request, void* arg) {
  int r;
  do r = ioctl(fd, request, arg);
  while (r == -1 && errno == EINTR);
  return r;
}

Status Errno(const std::string& what) {
  const int e = errno;
  return {(e == ENODEV || e == ENOENT) ? Code::kNotFound : Code::kIo, what + ": " + std::strerror(e)};
}

Nanos MonotonicNow() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<Nanos>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

}  // namespace

Status V4l2Camera::Open(const CameraConfig& config, std::unique_ptr<Camera>& out) {
  const std::string& path = config.device;
  const int fd = ::open(path.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return Errno("device: " + path);
  v4l2_capability cap{};
  if (Xioctl(fd, VIDIOC_QUERYCAP, &cap) != 0) {
    Status s = Errno("device: " + path + ": VIDIOC_QUERYCAP (not a V4L2 device?)");
    ::close(fd);
    return s;
  }
  const std::uint32_t caps =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
  std::string why;
  if (!(caps & V4L2_CAP_VIDEO_CAPTURE))
    why = (caps & V4L2_CAP_VIDEO_CAPTURE_MPLANE)
              ? "is a multi-planar capture node (use the libcamera backend)"
              : "is not a video capture node";
  else if (!(caps & V4L2_CAP_STREAMING))
    why = "does not support streaming I/O";
  if (!why.empty()) {
    ::close(fd);
    return {Code::kUnsupported, "device: " + path + " " + why};
  }
  const std::string card(reinterpret_cast<const char*>(cap.card));
  L()->info("{}: {} ({})", path, card, reinterpret_cast<const char*>(cap.driver));
  out.reset(new V4l2Camera(fd, path, card, config));
  return Status::Ok();
}

V4l2Camera::V4l2Camera(int fd, std::string path, std::string card, const CameraConfig& config)
    : fd_(fd), path_(std::move(path)), card_(std::move(card)),
      buffer_count_(config.buffers), strict_controls_(config.strict_controls) {}

V4l2Camera::~V4l2Camera() {
  (void)Stop();
  if (fd_ >= 0) ::close(fd_);
}

Status V4l2Camera::Ioctl(unsigned long request, void* arg, const char* what) const {
  if (Xioctl(fd_, request, arg) != 0) return Errno(path_ + ": " + what);
  return Status::Ok();
}

std::string V4l2Camera::SizesOffered(std::uint32_t fourcc) const {
  std::string out;
  v4l2_frmsizeenum fs{};
  fs.pixel_format = fourcc;
  for (fs.index = 0; Xioctl(fd_, VIDIOC_ENUM_FRAMESIZES, &fs) == 0 && fs.index < 64; ++fs.index) {
    if (fs.type == V4L2_FRMSIZE_TYPE_DISCRETE) {
      out += (out.empty() ? "" : ", ") + std::to_string(fs.discrete.width) + "x" +
             std::to_string(fs.discrete.height);
    } else {
      out = std::to_string(fs.stepwise.min_width) + "x" + std::to_string(fs.stepwise.min_height) +
            " to " + std::to_string(fs.stepwise.max_width) + "x" +
            std::to_string(fs.stepwise.max_height);
      break;
    }
  }
  return out;
}

Status V4l2Camera::SetFrameInterval(std::uint32_t fourcc, int width, int height, double exposure_us) {
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(fd_, VIDIOC_G_PARM, &parm) != 0 ||
      !(parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME)) {
    L()->info("{}: the driver sets no frame interval; keeping its own", path_);
    return Status::Ok();
  }
  std::vector<Fraction> offered;
  v4l2_frmivalenum fi{};
  fi.pixel_format = fourcc;
  fi.width = static_cast<std::uint32_t>(width);
  fi.height = static_cast<std::uint32_t>(height);
  for (fi.index = 0; Xioctl(fd_, VIDIOC_ENUM_FRAMEINTERVALS, &fi) == 0 && fi.index < 64; ++fi.index) {
    if (fi.type == V4L2_FRMIVAL_TYPE_DISCRETE) {
      offered.push_back({fi.discrete.numerator, fi.discrete.denominator});
      continue;
    }
    // Stepwise or continuous: the exposure itself (whole microseconds) between the bounds.
    offered.push_back({fi.stepwise.min.numerator, fi.stepwise.min.denominator});
    offered.push_back({fi.stepwise.max.numerator, fi.stepwise.max.denominator});
    const Fraction want{static_cast<std::uint32_t>(std::ceil(exposure_us)), 1000000};
    if (want.Seconds() > offered[offered.size() - 2].Seconds() && want.Seconds() < offered.back().Seconds())
      offered.push_back(want);
    break;
  }
  const std::optional<Fraction> chosen = ChooseFrameInterval(exposure_us, offered);
  if (!chosen) return Status::Ok();
  parm.parm.capture.timeperframe.numerator = chosen->numerator;
  parm.parm.capture.timeperframe.denominator = chosen->denominator;
  if (Status s = Ioctl(VIDIOC_S_PARM, &parm, "VIDIOC_S_PARM"); !s.ok()) {
    if (strict_controls_) return s;
    L()->warn("{} (continuing: camera.strict_controls is off)", s.message());
    return Status::Ok();
  }
  L()->debug("{}: frame interval {}/{} s for {} us exposures", path_,
             parm.parm.capture.timeperframe.numerator, parm.parm.capture.timeperframe.denominator,
             exposure_us);
  return Status::Ok();
}

Nanos V4l2Camera::FrameInterval() const {
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (Xioctl(fd_, VIDIOC_G_PARM, &parm) == 0 && parm.parm.capture.timeperframe.denominator > 0)
    return static_cast<Nanos>(parm.parm.capture.timeperframe.numerator) * kNsPerSec /
           parm.parm.capture.timeperframe.denominator;
  return kNsPerSec / 5;  // unknown: assume a slow 5 fps, which errs towards an earlier start
}

Status V4l2Camera::QueryControls(ControlSet& out) const {
  out.clear();
  for (std::uint32_t id : PlannedControlIds()) {
    v4l2_queryctrl q{};
    q.id = id;
    if (Xioctl(fd_, VIDIOC_QUERYCTRL, &q) != 0 || (q.flags & V4L2_CTRL_FLAG_DISABLED)) continue;
    ControlInfo c;
    c.id = id;
    c.name = reinterpret_cast<const char*>(q.name);
    c.minimum = q.minimum;
    c.maximum = q.maximum;
    c.step = q.step;
    c.default_value = q.default_value;
    if (q.type == V4L2_CTRL_TYPE_MENU) {
      for (std::int64_t i = q.minimum; i <= q.maximum; ++i) {
        v4l2_querymenu m{};
        m.id = id;
        m.index = static_cast<std::uint32_t>(i);
        if (Xioctl(fd_, VIDIOC_QUERYMENU, &m) == 0) c.menu.push_back(i);
      }
    }
    out[id] = c;
  }
  return Status::Ok();
}

Status V4l2Camera::ApplyControls(const ControlPlan& plan) {
  for (const ControlWrite& w : plan.writes) {
    v4l2_control c{};
    c.id = w.id;
    c.value = static_cast<std::int32_t>(w.value);
    if (Xioctl(fd_, VIDIOC_S_CTRL, &c) != 0) {
      Status s = Errno(path_ + ": set " + w.what);
      if (strict_controls_) return s;
      L()->warn("{} (continuing: camera.strict_controls is off)", s.message());
      continue;
    }
    L()->debug("{}: {}", path_, w.what);
  }
  for (const std::string& n : plan.notes) L()->info("{}: note: {}", path_, n);
  return Status::Ok();
}

Status V4l2Camera::Configure(const CameraSettings& settings) {
  if (streaming_) return {Code::kInvalidArgument, "Configure while streaming"};
  std::vector<std::uint32_t> offered;
  v4l2_fmtdesc d{};
  d.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  for (d.index = 0; Xioctl(fd_, VIDIOC_ENUM_FMT, &d) == 0; ++d.index) offered.push_back(d.pixelformat);
  std::uint32_t fourcc = 0;
  ER_RETURN_IF_ERROR(ChooseFormat(settings.pixel_format, offered, fourcc));
  if (FormatName(fourcc) != settings.pixel_format)
    L()->info("{}: {} is not offered; capturing {} and converting to RGB24", path_,
              settings.pixel_format, FormatName(fourcc));

  v4l2_format f{};
  f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  f.fmt.pix.width = static_cast<std::uint32_t>(settings.width);
  f.fmt.pix.height = static_cast<std::uint32_t>(settings.height);
  f.fmt.pix.pixelformat = fourcc;
  f.fmt.pix.field = V4L2_FIELD_NONE;
  ER_RETURN_IF_ERROR(Ioctl(VIDIOC_S_FMT, &f, "VIDIOC_S_FMT"));
  ER_RETURN_IF_ERROR(Ioctl(VIDIOC_G_FMT, &f, "VIDIOC_G_FMT"));
  if (f.fmt.pix.pixelformat != fourcc)
    return {Code::kUnsupported, "pixel_format: asked " + FormatName(fourcc) + ", the device set " +
                                    FormatName(f.fmt.pix.pixelformat)};
  ER_RETURN_IF_ERROR(CheckNegotiatedSize(settings.width, settings.height,
                                         static_cast<int>(f.fmt.pix.width),
                                         static_cast<int>(f.fmt.pix.height), SizesOffered(fourcc)));
  if (f.fmt.pix.field != V4L2_FIELD_NONE && f.fmt.pix.field != V4L2_FIELD_ANY)
    return {Code::kUnsupported, "pixel_format: the device delivers interlaced fields only"};

  ER_RETURN_IF_ERROR(SetFrameInterval(fourcc, settings.width, settings.height, settings.exposure_us));

  ControlSet controls;
  ER_RETURN_IF_ERROR(QueryControls(controls));
  ControlPlan plan;
  ER_RETURN_IF_ERROR(PlanControls(settings, controls, strict_controls_, plan));
  ER_RETURN_IF_ERROR(ApplyControls(plan));

  settings_ = settings;
  fourcc_ = fourcc;
  bytes_per_line_ = static_cast<int>(f.fmt.pix.bytesperline);
  yuv_ = YuvEncodingOf(f.fmt.pix.colorspace, f.fmt.pix.ycbcr_enc, f.fmt.pix.quantization);
  frame_interval_ns_ = FrameInterval();
  // Without an exposure control the device's own exposure is unknown; a frame interval bounds it.
  timing_exposure_us_ = plan.exposure_us > 0
                            ? plan.exposure_us
                            : std::max(settings.exposure_us, ToMs(frame_interval_ns_) * 1e3);
  if (plan.exposure_us == 0) plan.exposure_us = settings.exposure_us;
  plan_ = plan;
  configured_ = true;
  return Status::Ok();
}

void V4l2Camera::ReleaseBuffers() {
  for (Buffer& b : buffers_)
    if (b.addr) munmap(b.addr, b.length);
  buffers_.clear();
  v4l2_requestbuffers req{};
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  req.count = 0;
  (void)Xioctl(fd_, VIDIOC_REQBUFS, &req);
}

Status V4l2Camera::Start() {
  if (!configured_) return {Code::kInvalidArgument, "Start before Configure"};
  if (streaming_) return Status::Ok();
  v4l2_requestbuffers req{};
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  req.count = static_cast<std::uint32_t>(buffer_count_);
  ER_RETURN_IF_ERROR(Ioctl(VIDIOC_REQBUFS, &req, "VIDIOC_REQBUFS"));
  if (req.count < 2) {
    ReleaseBuffers();
    return {Code::kUnsupported, path_ + ": the driver gave " + std::to_string(req.count) +
                                    " buffers (needs 2)"};
  }
  for (std::uint32_t i = 0; i < req.count; ++i) {
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    b.index = i;
    Status s = Ioctl(VIDIOC_QUERYBUF, &b, "VIDIOC_QUERYBUF");
    void* addr = s.ok() ? mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset)
                        : MAP_FAILED;
    if (s.ok() && addr == MAP_FAILED) s = Errno(path_ + ": mmap");
    if (s.ok()) {
      buffers_.push_back({addr, b.length});
      s = Ioctl(VIDIOC_QBUF, &b, "VIDIOC_QBUF");
    }
    if (!s.ok()) {
      ReleaseBuffers();
      return s;
    }
  }
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  Status s = Ioctl(VIDIOC_STREAMON, &type, "VIDIOC_STREAMON");
  if (!s.ok()) {
    ReleaseBuffers();
    return s;
  }
  sequence_.Restart();
  streaming_ = true;
  L()->debug("{}: streaming {} {}x{} with {} buffers", path_, FormatName(fourcc_), settings_.width,
             settings_.height, buffers_.size());
  return Status::Ok();
}

Status V4l2Camera::Stop() {
  if (!streaming_) return Status::Ok();
  streaming_ = false;
  int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  Status s = Ioctl(VIDIOC_STREAMOFF, &type, "VIDIOC_STREAMOFF");
  ReleaseBuffers();
  return s;
}

Status V4l2Camera::Capture(CameraFrame& out, Nanos timeout) {
  if (!streaming_) return {Code::kInvalidArgument, path_ + ": Capture before Start"};
  const Nanos deadline = MonotonicNow() + timeout;
  for (;;) {
    const Nanos left = deadline - MonotonicNow();
    if (left <= 0)
      return {Code::kTimeout, path_ + ": no frame in " + std::to_string(ToMs(timeout)) + " ms"};
    pollfd p{fd_, POLLIN, 0};
    const int r = poll(&p, 1, static_cast<int>((left + kNsPerMs - 1) / kNsPerMs));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return Errno(path_ + ": poll");
    if (r == 0) continue;  // the deadline check above reports the timeout
    if (p.revents & (POLLERR | POLLHUP | POLLNVAL))
      return {Code::kIo, path_ + ": poll reports an error (device gone?)"};
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (Xioctl(fd_, VIDIOC_DQBUF, &b) != 0) {
      if (errno == EAGAIN) continue;
      return Errno(path_ + ": VIDIOC_DQBUF");
    }
    BufferTime t;
    t.timestamp_ns = static_cast<std::int64_t>(b.timestamp.tv_sec) * kNsPerSec +
                     static_cast<std::int64_t>(b.timestamp.tv_usec) * 1000;
    t.flags = b.flags;
    t.dequeued_ns = MonotonicNow();
    std::int64_t dropped = 0;
    const std::int64_t seq = sequence_.Next(b.sequence, dropped);
    if (dropped > 0) L()->debug("{}: {} frames dropped before sequence {}", path_, dropped, seq);
    Status s;
    if (b.flags & V4L2_BUF_FLAG_ERROR) {
      L()->warn("{}: buffer {} flagged as corrupt; skipping it", path_, seq);
      s = {Code::kDataLoss, "corrupt buffer"};
    } else if (b.index >= buffers_.size()) {
      s = {Code::kIo, path_ + ": DQBUF returned buffer " + std::to_string(b.index)};
    } else {
      NativeImage img;
      img.bytes = {static_cast<const std::uint8_t*>(buffers_[b.index].addr),
                   std::min<std::size_t>(b.bytesused, buffers_[b.index].length)};
      img.format = FormatName(fourcc_);
      img.width = settings_.width;
      img.height = settings_.height;
      img.stride = bytes_per_line_;
      img.yuv = yuv_;
      s = ToRgb24(img, out.data, plan_.software_gains);
    }
    Status q = Ioctl(VIDIOC_QBUF, &b, "VIDIOC_QBUF");
    if (!q.ok()) return q;
    if (s.code() == Code::kDataLoss) {
      L()->warn("{}: frame {}: {}; taking the next", path_, seq, s.message());
      continue;
    }
    ER_RETURN_IF_ERROR(s);
    out.width = settings_.width;
    out.height = settings_.height;
    out.pixel_format = "RGB24";
    out.exposure_start_ns = ExposureStartNs(t, timing_exposure_us_, frame_interval_ns_);
    out.sequence = seq;
    out.exposure_us = plan_.exposure_us;
    out.gain = plan_.gain;
    out.white_balance = plan_.white_balance;
    return Status::Ok();
  }
}

}  // namespace er::hal::v4l2

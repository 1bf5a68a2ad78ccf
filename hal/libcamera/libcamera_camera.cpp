#include "hal/libcamera/libcamera_camera.h"

#include <sys/mman.h>
#include <time.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>

#include <libcamera/libcamera.h>

#include "common/log.h"
#include "hal/drivers/frame_sequence.h"
#include "hal/drivers/pixel_convert.h"
#include "hal/libcamera/libcamera_logic.h"

namespace er::hal::libcam {
namespace lc = ::libcamera;

namespace {

auto L() { return Log("libcamera"); }

// The version differences live here. 0.0.x before 0.0.1 named plane fds FileDescriptor (.fd());
// 0.0.1 and later use SharedFD (.get()).
int PlaneFd(const lc::FrameBuffer::Plane& p) {
#if defined(LIBCAMERA_VERSION_MAJOR) && LIBCAMERA_VERSION_MAJOR == 0 && \
    LIBCAMERA_VERSION_MINOR == 0 && LIBCAMERA_VERSION_PATCH < 1
  return p.fd.fd();
#else
  return p.fd.get();
#endif
}

Range RangeOf(const lc::ControlInfoMap& m, const lc::ControlId& id) {
  Range r;
  auto it = m.find(&id);
  if (it == m.end()) return r;
  r.present = true;
  const lc::ControlInfo& info = it->second;
  auto num = [&](const lc::ControlValue& v) -> double {
    if (v.isNone() || v.isArray()) return 0;
    switch (v.type()) {
      case lc::ControlTypeInteger32: return v.get<std::int32_t>();
      case lc::ControlTypeInteger64: return static_cast<double>(v.get<std::int64_t>());
      case lc::ControlTypeFloat: return v.get<float>();
      case lc::ControlTypeBool: return v.get<bool>() ? 1 : 0;
      default: return 0;
    }
  };
  r.min = num(info.min());
  r.max = num(info.max());
  if (r.max <= r.min) r.max = 1e12;  // an open range: the camera says nothing
  return r;
}

Nanos Now(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<Nanos>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

// A stamp older than this on both clocks is on neither: frames complete within a frame time.
constexpr Nanos kMaxStampAgeNs = 5 * kNsPerSec;
// Frames whose metadata still shows other exposure or gain than planned, before the camera
// counts as not honouring the manual controls (the Pi applies them within a few frames).
constexpr int kMaxUnappliedFrames = 30;

}  // namespace

struct LibcameraCamera::Impl {
  std::unique_ptr<lc::CameraManager> manager;
  std::shared_ptr<lc::Camera> camera;
  std::unique_ptr<lc::CameraConfiguration> config;
  std::unique_ptr<lc::FrameBufferAllocator> allocator;
  std::vector<std::unique_ptr<lc::Request>> requests;
  struct Mapping {
    void* base = nullptr;
    std::size_t length = 0;
    const std::uint8_t* data = nullptr;
    std::size_t size = 0;
  };
  std::map<const lc::FrameBuffer*, Mapping> maps;
  CameraConfig cfg;
  CameraSettings settings;
  FormatChoice format;
  ControlPlan plan;
  int stride = 0;
  bool configured = false;
  bool streaming = false;
  Nanos frame_duration_ns = kNsPerSec / 5;  // until metadata tells; errs towards an earlier start
  std::optional<StampClockChoice> stamp_clock;  // found from the first frame after Start
  bool controls_applied = false;                // a frame has shown the planned controls
  int unapplied_frames = 0;
  SequenceTracker sequence;

  std::mutex mu;
  std::condition_variable cv;
  std::deque<lc::Request*> done;

  void OnRequestCompleted(lc::Request* r) {
    if (r->status() == lc::Request::RequestCancelled) return;
    std::lock_guard lock(mu);
    done.push_back(r);
    cv.notify_all();
  }

  void SetControls(lc::ControlList& c) const {
    if (plan.ae_off) c.set(lc::controls::AeEnable, false);
#ifdef ER_LIBCAMERA_HAS_MODE_CONTROLS
    if (plan.exposure_manual) c.set(lc::controls::ExposureTimeMode, lc::controls::ExposureTimeModeManual);
    if (plan.gain_manual) c.set(lc::controls::AnalogueGainMode, lc::controls::AnalogueGainModeManual);
#endif
    if (plan.exposure_time_us) c.set(lc::controls::ExposureTime, *plan.exposure_time_us);
    if (plan.analogue_gain) c.set(lc::controls::AnalogueGain, *plan.analogue_gain);
    if (plan.awb_off) c.set(lc::controls::AwbEnable, false);
    if (plan.colour_gains)
      c.set(lc::controls::ColourGains, {(*plan.colour_gains)[0], (*plan.colour_gains)[1]});
  }

  void Unmap() {
    for (auto& [fb, m] : maps) munmap(m.base, m.length);
    maps.clear();
  }

  void Free() {
    requests.clear();
    Unmap();
    if (allocator && config && !config->empty()) allocator->free(config->at(0).stream());
    allocator.reset();
  }

  ~Impl() {
    if (streaming) camera->stop();
    Free();
    if (camera) {
      camera->requestCompleted.disconnect(this, &Impl::OnRequestCompleted);
      camera->release();
    }
    camera.reset();
    if (manager) manager->stop();
  }
};

LibcameraCamera::LibcameraCamera(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LibcameraCamera::~LibcameraCamera() = default;

std::string LibcameraCamera::Name() const { return "libcamera:" + impl_->camera->id(); }

Status LibcameraCamera::ListCameras(std::vector<std::string>& ids) {
  lc::CameraManager manager;
  if (int r = manager.start(); r < 0)
    return {Code::kIo, "libcamera: CameraManager start failed (" + std::to_string(r) + ")"};
  ids.clear();
  for (const auto& c : manager.cameras()) ids.push_back(c->id());
  manager.stop();
  return Status::Ok();
}

Status LibcameraCamera::Open(const CameraConfig& config, std::unique_ptr<Camera>& out) {
  auto impl = std::make_unique<Impl>();
  impl->cfg = config;
  impl->manager = std::make_unique<lc::CameraManager>();
  if (int r = impl->manager->start(); r < 0) {
    impl->manager.reset();
    return {Code::kIo, "device: libcamera CameraManager start failed (" + std::to_string(r) + ")"};
  }
  const auto cameras = impl->manager->cameras();
  if (WantsFirstCamera(config.device)) {
    if (!cameras.empty()) impl->camera = cameras.front();
  } else {
    impl->camera = impl->manager->get(config.device);
  }
  if (!impl->camera) {
    std::string have;
    for (const auto& c : cameras) have += (have.empty() ? "" : ", ") + c->id();
    return {Code::kNotFound, "device: libcamera has no camera \"" + config.device + "\" (" +
                                 (have.empty() ? std::string("it lists none") : "it lists " + have) +
                                 ")"};
  }
  if (impl->camera->acquire() < 0) {
    const std::string id = impl->camera->id();
    impl->camera.reset();
    return {Code::kIo, "device: camera " + id + " is in use"};
  }
  impl->camera->requestCompleted.connect(impl.get(), &Impl::OnRequestCompleted);
  L()->info("camera {}", impl->camera->id());
  out.reset(new LibcameraCamera(std::move(impl)));
  return Status::Ok();
}

Status LibcameraCamera::Configure(const CameraSettings& settings) {
  Impl& d = *impl_;
  if (d.streaming) return {Code::kInvalidArgument, "Configure while streaming"};
  d.Free();
  FormatChoice format;
  ER_RETURN_IF_ERROR(ChooseFormat(settings.pixel_format, format));
  if (!CanConvert(format.native))
    return {Code::kUnsupported, "pixel_format: " + settings.pixel_format + " cannot be converted in this build"};
  // A vector: libcamera 0.0.x takes StreamRoles (a vector), 0.4 and later a Span of roles.
  const std::vector<lc::StreamRole> roles{lc::StreamRole::StillCapture};
  d.config = d.camera->generateConfiguration(roles);
  if (!d.config || d.config->empty())
    return {Code::kUnsupported, "pixel_format: the camera has no still-capture stream"};
  lc::StreamConfiguration& sc = d.config->at(0);
  const lc::PixelFormat want = lc::PixelFormat::fromString(format.libcamera_name);
  sc.pixelFormat = want;
  sc.size = lc::Size(static_cast<unsigned>(settings.width), static_cast<unsigned>(settings.height));
  sc.bufferCount = static_cast<unsigned>(d.cfg.buffers);
  const lc::CameraConfiguration::Status v = d.config->validate();
  if (v == lc::CameraConfiguration::Invalid)
    return {Code::kUnsupported, "pixel_format, width, height: the camera rejects " +
                                    format.libcamera_name + " " + sc.size.toString()};
  if (sc.pixelFormat != want)
    return {Code::kUnsupported, "pixel_format: the camera gives " + sc.pixelFormat.toString() +
                                    " instead of " + format.libcamera_name};
  if (static_cast<int>(sc.size.width) != settings.width ||
      static_cast<int>(sc.size.height) != settings.height)
    return {Code::kUnsupported, "width, height: " + std::to_string(settings.width) + "x" +
                                    std::to_string(settings.height) + " asked, the camera gives " +
                                    sc.size.toString()};
  if (int r = d.camera->configure(d.config.get()); r < 0)
    return {Code::kIo, "camera configure failed (" + std::to_string(r) + ")"};

  const lc::ControlInfoMap& info = d.camera->controls();
  ControlsOffered offered;
  offered.ae_enable = RangeOf(info, lc::controls::AeEnable);
  offered.exposure_time_us = RangeOf(info, lc::controls::ExposureTime);
  offered.analogue_gain = RangeOf(info, lc::controls::AnalogueGain);
  offered.awb_enable = RangeOf(info, lc::controls::AwbEnable);
  offered.colour_gains = RangeOf(info, lc::controls::ColourGains);
#ifdef ER_LIBCAMERA_HAS_MODE_CONTROLS
  offered.exposure_time_mode = RangeOf(info, lc::controls::ExposureTimeMode);
  offered.analogue_gain_mode = RangeOf(info, lc::controls::AnalogueGainMode);
#endif
  ControlPlan plan;
  ER_RETURN_IF_ERROR(PlanControls(settings, offered, d.cfg.strict_controls, plan));
  for (const std::string& n : plan.notes) L()->info("{}: note: {}", d.camera->id(), n);
  if (plan.exposure_us == 0) plan.exposure_us = settings.exposure_us;

  d.allocator = std::make_unique<lc::FrameBufferAllocator>(d.camera);
  if (int r = d.allocator->allocate(sc.stream()); r < 0)
    return {Code::kIo, "buffer allocation failed (" + std::to_string(r) + ")"};
  for (const auto& fb : d.allocator->buffers(sc.stream())) {
    const auto& planes = fb->planes();
    if (planes.empty()) return {Code::kIo, "a frame buffer without planes"};
    // Packed formats have one plane; map from the start of its fd to the end of the plane.
    const lc::FrameBuffer::Plane& p = planes[0];
    const std::size_t length = static_cast<std::size_t>(p.offset) + p.length;
    void* base = mmap(nullptr, length, PROT_READ, MAP_SHARED, PlaneFd(p), 0);
    if (base == MAP_FAILED) {
      d.Free();
      return {Code::kIo, "mmap of a frame buffer failed"};
    }
    d.maps[fb.get()] = {base, length, static_cast<const std::uint8_t*>(base) + p.offset, p.length};
  }
  d.settings = settings;
  d.format = format;
  d.plan = plan;
  d.stride = static_cast<int>(sc.stride);
  d.configured = true;
  return Status::Ok();
}

Status LibcameraCamera::Start() {
  Impl& d = *impl_;
  if (!d.configured) return {Code::kInvalidArgument, "Start before Configure"};
  if (d.streaming) return Status::Ok();
  lc::Stream* stream = d.config->at(0).stream();
  d.requests.clear();
  for (const auto& fb : d.allocator->buffers(stream)) {
    std::unique_ptr<lc::Request> r = d.camera->createRequest();
    if (!r || r->addBuffer(stream, fb.get()) < 0) return {Code::kIo, "cannot create a request"};
    d.SetControls(r->controls());
    d.requests.push_back(std::move(r));
  }
  lc::ControlList start(d.camera->controls());
  d.SetControls(start);
  if (int r = d.camera->start(&start); r < 0)
    return {Code::kIo, "camera start failed (" + std::to_string(r) + ")"};
  d.streaming = true;
  {
    std::lock_guard lock(d.mu);
    d.done.clear();
  }
  d.sequence.Restart();
  d.stamp_clock.reset();
  d.controls_applied = false;
  d.unapplied_frames = 0;
  for (auto& r : d.requests)
    if (int e = d.camera->queueRequest(r.get()); e < 0)
      return {Code::kIo, "queueRequest failed (" + std::to_string(e) + ")"};
  return Status::Ok();
}

Status LibcameraCamera::Stop() {
  Impl& d = *impl_;
  if (!d.streaming) return Status::Ok();
  d.streaming = false;
  const int r = d.camera->stop();  // completes every pending request as cancelled
  std::lock_guard lock(d.mu);
  d.done.clear();
  return r < 0 ? Status(Code::kIo, "camera stop failed (" + std::to_string(r) + ")") : Status::Ok();
}

Status LibcameraCamera::Capture(CameraFrame& out, Nanos timeout) {
  Impl& d = *impl_;
  if (!d.streaming) return {Code::kInvalidArgument, "Capture before Start"};
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(timeout);
  for (;;) {
    lc::Request* r = nullptr;
    {
      std::unique_lock lock(d.mu);
      if (!d.cv.wait_until(lock, deadline, [&] { return !d.done.empty(); }))
        return {Code::kTimeout, "no frame in " + std::to_string(ToMs(timeout)) + " ms"};
      r = d.done.front();
      d.done.pop_front();
    }
    const lc::ControlList& md = r->metadata();
    lc::FrameBuffer* fb = r->buffers().begin()->second;
    const lc::FrameMetadata& fm = fb->metadata();
    std::int64_t dropped = 0;
    const std::int64_t seq = d.sequence.Next(fm.sequence, dropped);
    if (dropped > 0) L()->debug("{} frames dropped before sequence {}", dropped, seq);
    if (auto fd = md.get(lc::controls::FrameDuration)) d.frame_duration_ns = *fd * 1000;
    Status s;
    bool not_yet_manual = false;
    if (fm.status != lc::FrameMetadata::FrameSuccess) {
      s = {Code::kDataLoss, "frame not captured completely"};
    } else {
      const Impl::Mapping& m = d.maps.at(fb);
      NativeImage img;
      img.bytes = {m.data, fm.planes().empty() ? m.size
                                               : std::min<std::size_t>(m.size, fm.planes()[0].bytesused)};
      img.format = d.format.native;
      img.width = d.settings.width;
      img.height = d.settings.height;
      img.stride = d.stride;
      s = ToRgb24(img, out.data, d.plan.software_gains);
    }
    if (s.ok()) {
      const auto exposure = md.get(lc::controls::ExposureTime);
      const auto gain = md.get(lc::controls::AnalogueGain);
      out.width = d.settings.width;
      out.height = d.settings.height;
      out.pixel_format = "RGB24";
      out.exposure_us = exposure ? *exposure : d.plan.exposure_us;
      out.gain = gain ? *gain : d.plan.gain;
      out.white_balance = d.plan.white_balance;
      out.sequence = seq;
      const auto sensor = md.get(lc::controls::SensorTimestamp);
      const Nanos stamp = sensor && *sensor > 0 ? *sensor : static_cast<Nanos>(fm.timestamp);
      if (!d.stamp_clock) {
        StampClockChoice c;
        s = ChooseStampClock(stamp, Now(CLOCK_MONOTONIC), Now(CLOCK_BOOTTIME), kMaxStampAgeNs, c);
        if (s.ok()) {
          d.stamp_clock = c;
          L()->info("{}: frame timestamps are on {}", d.camera->id(),
                    c.clock == StampClock::kMonotonic ? "CLOCK_MONOTONIC" : "CLOCK_BOOTTIME");
        }
      }
      if (s.ok())
        out.exposure_start_ns =
            ExposureStartNs(sensor ? std::optional<std::int64_t>(*sensor) : std::nullopt,
                            fm.timestamp, out.exposure_us, d.frame_duration_ns) +
            d.stamp_clock->to_monotonic_ns;
      if (s.ok() && !d.controls_applied) {
        d.controls_applied =
            ControlsApplied(d.plan, exposure ? std::optional<double>(*exposure) : std::nullopt,
                            gain ? std::optional<double>(*gain) : std::nullopt);
        if (!d.controls_applied && ++d.unapplied_frames > kMaxUnappliedFrames)
          s = {Code::kUnsupported,
               "exposure_us, gain: after " + std::to_string(kMaxUnappliedFrames) +
                   " frames the camera still reports " + std::to_string(out.exposure_us) +
                   " us at gain " + std::to_string(out.gain) + " (asked " +
                   std::to_string(d.plan.exposure_us) + " us, " + std::to_string(d.plan.gain) + ")"};
        else if (!d.controls_applied)
          not_yet_manual = true;
      }
    }
    r->reuse(lc::Request::ReuseBuffers);
    d.SetControls(r->controls());
    if (int e = d.camera->queueRequest(r); e < 0)
      return {Code::kIo, "queueRequest failed (" + std::to_string(e) + ")"};
    if (s.code() == Code::kDataLoss) {
      L()->warn("frame {}: {}; taking the next", seq, s.message());
      continue;
    }
    if (not_yet_manual) {
      L()->debug("frame {}: exposed before the manual controls took effect; taking the next", seq);
      continue;
    }
    return s;
  }
}

}  // namespace er::hal::libcam

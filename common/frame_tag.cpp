#include "common/frame_tag.h"

namespace er {

const char* PassName(Pass p) {
  switch (p) {
    case Pass::kRange: return "range";
    case Pass::kColour: return "colour";
    case Pass::kCalibration: return "calibration";
  }
  return "?";
}

bool ParsePass(const std::string& s, Pass& out) {
  for (Pass p : {Pass::kRange, Pass::kColour, Pass::kCalibration}) {
    if (s == PassName(p)) {
      out = p;
      return true;
    }
  }
  return false;
}

const char* SubjectName(Subject s) {
  switch (s) {
    case Subject::kNone: return "none";
    case Subject::kBoard: return "board";
    case Subject::kWhiteCard: return "white-card";
    case Subject::kBackdrop: return "backdrop";
  }
  return "?";
}

bool ParseSubject(const std::string& s, Subject& out) {
  for (Subject k : {Subject::kNone, Subject::kBoard, Subject::kWhiteCard, Subject::kBackdrop}) {
    if (s == SubjectName(k)) {
      out = k;
      return true;
    }
  }
  return false;
}

nlohmann::json FrameTag::ToJson() const {
  return {{"session_id", session_id},
          {"seq", seq},
          {"pass", PassName(pass)},
          {"light_id", light_id},
          {"laser_on", laser_on},
          {"laser", laser},
          {"board_tilt", board_tilt},
          {"subject", SubjectName(subject)},
          {"step_index", step_index},
          {"commanded_angle_deg", commanded_angle_deg},
          {"measured_angle_deg", measured_angle_deg},
          {"capture_ns", capture_ns},
          {"settled_ns", settled_ns},
          {"exposure_us", exposure_us},
          {"gain", gain},
          {"white_balance", white_balance},
          {"device", device},
          {"pixel_format", pixel_format},
          {"width", width},
          {"height", height},
          {"payload_crc32c", payload_crc32c}};
}

namespace {

template <typename T>
Status Get(const nlohmann::json& j, const char* key, T& out) {
  auto it = j.find(key);
  if (it == j.end()) return {Code::kInvalidArgument, std::string("tag.") + key + ": missing"};
  try {
    if constexpr (std::is_same_v<T, std::string>) {
      if (!it->is_string()) throw std::runtime_error("");
    } else if constexpr (std::is_same_v<T, bool>) {
      if (!it->is_boolean()) throw std::runtime_error("");
    } else if constexpr (std::is_arithmetic_v<T>) {
      if (!it->is_number()) throw std::runtime_error("");
      if constexpr (std::is_unsigned_v<T>) {
        if (it->is_number_integer() && it->template get<std::int64_t>() < 0)
          throw std::runtime_error("");
      }
    }
    out = it->template get<T>();
  } catch (const std::exception&) {
    return {Code::kInvalidArgument, std::string("tag.") + key + ": wrong type"};
  }
  return Status::Ok();
}

}  // namespace

Status FrameTag::FromJson(const nlohmann::json& j, FrameTag& out) {
  if (!j.is_object()) return {Code::kInvalidArgument, "tag: expected a JSON object"};
  FrameTag t;
  std::string pass;
  ER_RETURN_IF_ERROR(Get(j, "session_id", t.session_id));
  ER_RETURN_IF_ERROR(Get(j, "seq", t.seq));
  ER_RETURN_IF_ERROR(Get(j, "pass", pass));
  if (!ParsePass(pass, t.pass))
    return {Code::kInvalidArgument, "tag.pass: expected range, colour or calibration, got " + pass};
  ER_RETURN_IF_ERROR(Get(j, "light_id", t.light_id));
  ER_RETURN_IF_ERROR(Get(j, "laser_on", t.laser_on));
  ER_RETURN_IF_ERROR(Get(j, "laser", t.laser));
  ER_RETURN_IF_ERROR(Get(j, "board_tilt", t.board_tilt));
  if (!t.laser.empty() && !t.laser_on)
    return {Code::kInvalidArgument, "tag.laser: names a laser, but laser_on is false"};
  if (t.board_tilt < -1) return {Code::kInvalidArgument, "tag.board_tilt: expected -1 or an index"};
  std::string subject;
  ER_RETURN_IF_ERROR(Get(j, "subject", subject));
  if (!ParseSubject(subject, t.subject))
    return {Code::kInvalidArgument, "tag.subject: expected none, board, white-card or backdrop, got " + subject};
  if (t.pass != Pass::kCalibration && t.subject != Subject::kNone)
    return {Code::kInvalidArgument, "tag.subject: only a calibration frame has a subject"};
  ER_RETURN_IF_ERROR(Get(j, "step_index", t.step_index));
  ER_RETURN_IF_ERROR(Get(j, "commanded_angle_deg", t.commanded_angle_deg));
  ER_RETURN_IF_ERROR(Get(j, "measured_angle_deg", t.measured_angle_deg));
  ER_RETURN_IF_ERROR(Get(j, "capture_ns", t.capture_ns));
  ER_RETURN_IF_ERROR(Get(j, "settled_ns", t.settled_ns));
  ER_RETURN_IF_ERROR(Get(j, "exposure_us", t.exposure_us));
  ER_RETURN_IF_ERROR(Get(j, "gain", t.gain));
  auto wb = j.find("white_balance");
  if (wb == j.end() || !wb->is_array() || wb->size() != 3 || !(*wb)[0].is_number() ||
      !(*wb)[1].is_number() || !(*wb)[2].is_number())
    return {Code::kInvalidArgument, "tag.white_balance: expected [r, g, b] gains"};
  for (int i = 0; i < 3; ++i) t.white_balance[i] = (*wb)[i].get<double>();
  ER_RETURN_IF_ERROR(Get(j, "device", t.device));
  ER_RETURN_IF_ERROR(Get(j, "pixel_format", t.pixel_format));
  ER_RETURN_IF_ERROR(Get(j, "width", t.width));
  ER_RETURN_IF_ERROR(Get(j, "height", t.height));
  ER_RETURN_IF_ERROR(Get(j, "payload_crc32c", t.payload_crc32c));
  if (t.width < 0 || t.height < 0)
    return {Code::kInvalidArgument, "tag.width/height: must not be negative"};
  out = std::move(t);
  return Status::Ok();
}

}  // namespace er

#include "host/calibrate/reference_object.h"

#include "common/json_reader.h"

namespace er {

const char* ReferenceTypeName(ReferenceObject::Type) { return "sphere"; }

Status ParseReferenceObject(const nlohmann::json& j, ReferenceObject& out, const std::string& source) {
  Problems p;
  ReferenceObject ref;
  JsonReader r(j, "$", p);
  r.Enum("type", "", {"sphere"}, true);
  ref.type = ReferenceObject::Type::kSphere;
  // 1 mm to 1 m: anything the rig's camera can resolve and its table can carry.
  ref.diameter_mm = r.Number("diameter_mm", ref.diameter_mm, 1.0, 1000.0, true);
  r.Finish();
  ER_RETURN_IF_ERROR(p.ToStatus(source));
  out = ref;
  return Status::Ok();
}

Status LoadReferenceObject(const std::string& path, ReferenceObject& out) {
  nlohmann::json j;
  ER_RETURN_IF_ERROR(ReadJsonFile(path, j));
  return ParseReferenceObject(j, out, path);
}

}  // namespace er

#pragma once
// An object of known size that checks the rig's scale with no other truth at hand (etex
// calibrate --check): a ball whose diameter was measured with calipers, or is made to a
// tolerance (a bearing ball, a snooker ball). Described by a small JSON file like the boards
// (boards/reference-sphere-40mm.json; keys in docs/calibration.md).
#include <string>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace er {

struct ReferenceObject {
  enum class Type { kSphere };
  Type type = Type::kSphere;
  double diameter_mm = 0;
};

const char* ReferenceTypeName(ReferenceObject::Type t);  // "sphere"

// Reads and checks a reference file; errors name the file and the JSON path ("$.diameter_mm").
Status LoadReferenceObject(const std::string& path, ReferenceObject& out);
Status ParseReferenceObject(const nlohmann::json& j, ReferenceObject& out, const std::string& source);

}  // namespace er

#pragma once
// Lookups into JSON read from disk or from the rig that never throw (nlohmann's value() throws
// on a wrong type, and the capture path must not): a missing or mistyped field gives the default.
#include <cstdint>
#include <string>

#include <nlohmann/json.hpp>

namespace er::json {

inline const nlohmann::json& Field(const nlohmann::json& j, const char* key) {
  static const nlohmann::json kNull;
  if (!j.is_object()) return kNull;
  auto it = j.find(key);
  return it == j.end() ? kNull : *it;
}

inline std::string Str(const nlohmann::json& j, const char* key, const std::string& def = "") {
  const nlohmann::json& v = Field(j, key);
  return v.is_string() ? v.get<std::string>() : def;
}

inline std::uint64_t U64(const nlohmann::json& j, const char* key, std::uint64_t def = 0) {
  const nlohmann::json& v = Field(j, key);
  return v.is_number_unsigned() ? v.get<std::uint64_t>() : def;
}

inline std::uint32_t U32(const nlohmann::json& j, const char* key, std::uint32_t def = 0) {
  const nlohmann::json& v = Field(j, key);
  return v.is_number_unsigned() && v.get<std::uint64_t>() <= 0xFFFFFFFFu
             ? static_cast<std::uint32_t>(v.get<std::uint64_t>())
             : def;
}

}  // namespace er::json

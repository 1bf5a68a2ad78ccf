#include "common/json_reader.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

namespace er {
namespace {

std::string Describe(const nlohmann::json& j) {
  std::string s = j.dump();
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

std::string Range(double min, double max) {
  std::ostringstream ss;
  if (min > -1e299 && max < 1e299) ss << " in [" << min << ", " << max << "]";
  else if (min > -1e299) ss << " >= " << min;
  else if (max < 1e299) ss << " <= " << max;
  return ss.str();
}

}  // namespace

Status Problems::ToStatus(const std::string& source) const {
  if (items.empty()) return Status::Ok();
  std::string msg = source + ": " + std::to_string(items.size()) + " problem" +
                    (items.size() == 1 ? "" : "s");
  for (const auto& item : items) msg += "\n  " + item;
  return {Code::kInvalidArgument, msg};
}

JsonReader::JsonReader(const nlohmann::json& obj, std::string path, Problems& problems)
    : obj_(obj), path_(std::move(path)), problems_(problems) {
  if (!obj_.is_object()) {
    problems_.Add(path_, "expected an object, got " + Describe(obj_));
    valid_ = false;
  }
}

bool JsonReader::Has(const std::string& key) const { return valid_ && obj_.contains(key); }

const nlohmann::json* JsonReader::Lookup(const std::string& key, bool required) {
  if (!valid_) return nullptr;
  read_.push_back(key);
  auto it = obj_.find(key);
  if (it == obj_.end()) {
    if (required) problems_.Add(PathOf(key), "missing (required)");
    return nullptr;
  }
  return &*it;
}

double JsonReader::Number(const std::string& key, double def, double min, double max,
                          bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return def;
  if (!v->is_number() || !std::isfinite(v->get<double>()) || v->get<double>() < min ||
      v->get<double>() > max) {
    problems_.Add(PathOf(key), "expected a number" + Range(min, max) + ", got " + Describe(*v));
    return def;
  }
  return v->get<double>();
}

long long JsonReader::Integer(const std::string& key, long long def, long long min, long long max,
                              bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return def;
  if (!v->is_number_integer() || v->get<long long>() < min || v->get<long long>() > max) {
    problems_.Add(PathOf(key), "expected an integer" +
                                   Range(static_cast<double>(min), static_cast<double>(max)) +
                                   ", got " + Describe(*v));
    return def;
  }
  return v->get<long long>();
}

bool JsonReader::Bool(const std::string& key, bool def, bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return def;
  if (!v->is_boolean()) {
    problems_.Add(PathOf(key), "expected true or false, got " + Describe(*v));
    return def;
  }
  return v->get<bool>();
}

std::string JsonReader::String(const std::string& key, const std::string& def, bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return def;
  if (!v->is_string()) {
    problems_.Add(PathOf(key), "expected a string, got " + Describe(*v));
    return def;
  }
  return v->get<std::string>();
}

std::string JsonReader::Enum(const std::string& key, const std::string& def,
                             const std::vector<std::string>& choices, bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return def;
  if (v->is_string() &&
      std::find(choices.begin(), choices.end(), v->get<std::string>()) != choices.end())
    return v->get<std::string>();
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + ("\"" + c + "\"");
  problems_.Add(PathOf(key), "expected one of " + list + ", got " + Describe(*v));
  return def;
}

std::vector<double> JsonReader::Numbers(const std::string& key, const std::vector<double>& def,
                                        std::size_t n, bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return def;
  bool ok = v->is_array() && (n == 0 || v->size() == n);
  if (ok)
    for (const auto& e : *v) ok = ok && e.is_number() && std::isfinite(e.get<double>());
  if (!ok) {
    problems_.Add(PathOf(key), (n ? "expected an array of " + std::to_string(n) + " numbers"
                                  : std::string("expected an array of numbers")) +
                                   ", got " + Describe(*v));
    return def;
  }
  return v->get<std::vector<double>>();
}

const nlohmann::json* JsonReader::Raw(const std::string& key, bool required) {
  return Lookup(key, required);
}

void JsonReader::Object(const std::string& key, const std::function<void(JsonReader&)>& fn,
                        bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return;
  JsonReader sub(*v, PathOf(key), problems_);
  if (!v->is_object()) return;
  fn(sub);
  sub.Finish();
}

void JsonReader::ObjectArray(const std::string& key,
                             const std::function<void(JsonReader&, std::size_t)>& fn,
                             bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return;
  if (!v->is_array()) {
    problems_.Add(PathOf(key), "expected an array of objects, got " + Describe(*v));
    return;
  }
  for (std::size_t i = 0; i < v->size(); ++i) {
    JsonReader sub((*v)[i], PathOf(key) + "[" + std::to_string(i) + "]", problems_);
    if (!(*v)[i].is_object()) continue;
    fn(sub, i);
    sub.Finish();
  }
}

void JsonReader::ObjectMap(const std::string& key,
                           const std::function<void(const std::string&, JsonReader&)>& fn,
                           bool required) {
  const auto* v = Lookup(key, required);
  if (!v) return;
  if (!v->is_object()) {
    problems_.Add(PathOf(key), "expected an object of named entries, got " + Describe(*v));
    return;
  }
  for (auto it = v->begin(); it != v->end(); ++it) {
    JsonReader sub(it.value(), PathOf(key) + "." + it.key(), problems_);
    if (!it.value().is_object()) continue;
    fn(it.key(), sub);
    sub.Finish();
  }
}

void JsonReader::Finish() {
  if (!valid_) return;
  for (auto it = obj_.begin(); it != obj_.end(); ++it) {
    if (std::find(read_.begin(), read_.end(), it.key()) == read_.end())
      problems_.Add(PathOf(it.key()), "unknown key");
  }
}

Status ReadJsonFile(const std::string& file, nlohmann::json& out) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return {Code::kNotFound, file + ": cannot open"};
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  try {
    out = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Turn the byte offset into a line and column a person can find.
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i + 1 < e.byte && i < text.size(); ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    return {Code::kInvalidArgument, file + ":" + std::to_string(line) + ":" +
                                        std::to_string(col) + ": JSON syntax error"};
  }
  return Status::Ok();
}

}  // namespace er

#pragma once
// One validation pass over a JSON document: each Reader reads the keys of one object, records
// every problem with its JSON path and what was expected, and on Finish() reports the keys it
// never read as unknown. Loaders read everything through it, so no value escapes the check.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace er {

struct Problems {
  std::vector<std::string> items;  // "$.camera.width: expected an integer >= 1, got -3"
  void Add(const std::string& path, const std::string& what) { items.push_back(path + ": " + what); }
  bool empty() const { return items.empty(); }
  // All problems, one per line, as an invalid-argument Status prefixed with `source`.
  Status ToStatus(const std::string& source) const;
};

class JsonReader {
 public:
  // `path` is the JSON path of `obj` ("$" for the root). A non-object is reported at once.
  JsonReader(const nlohmann::json& obj, std::string path, Problems& problems);

  bool Has(const std::string& key) const;
  const std::string& path() const { return path_; }
  std::string PathOf(const std::string& key) const { return path_ + "." + key; }

  // Each getter returns the default (and records nothing) when the key is absent and not
  // required; on a wrong type or range it records the problem and returns the default.
  double Number(const std::string& key, double def, double min = -1e300, double max = 1e300,
                bool required = false);
  long long Integer(const std::string& key, long long def, long long min = -(1LL << 62),
                    long long max = 1LL << 62, bool required = false);
  bool Bool(const std::string& key, bool def, bool required = false);
  std::string String(const std::string& key, const std::string& def, bool required = false);
  // One of `choices`.
  std::string Enum(const std::string& key, const std::string& def,
                   const std::vector<std::string>& choices, bool required = false);
  // Array of exactly n numbers (n = 0: any length).
  std::vector<double> Numbers(const std::string& key, const std::vector<double>& def,
                              std::size_t n = 0, bool required = false);
  // The raw value, marked as read; nullptr when absent (recorded when required).
  const nlohmann::json* Raw(const std::string& key, bool required = false);
  // Calls fn with a reader for the sub-object; records a problem if it is not an object.
  void Object(const std::string& key, const std::function<void(JsonReader&)>& fn,
              bool required = false);
  // Calls fn for each element of an array of objects.
  void ObjectArray(const std::string& key, const std::function<void(JsonReader&, std::size_t)>& fn,
                   bool required = false);
  // Calls fn for each member of an object whose members are objects (a name -> object map).
  void ObjectMap(const std::string& key,
                 const std::function<void(const std::string&, JsonReader&)>& fn,
                 bool required = false);

  void Fail(const std::string& key, const std::string& what) { problems_.Add(PathOf(key), what); }
  // Reports every key that no getter read.
  void Finish();

 private:
  const nlohmann::json* Lookup(const std::string& key, bool required);

  const nlohmann::json& obj_;
  std::string path_;
  Problems& problems_;
  std::vector<std::string> read_;
  bool valid_ = true;
};

// Parses a JSON file; a syntax error names the file, line and column.
Status ReadJsonFile(const std::string& file, nlohmann::json& out);

}  // namespace er

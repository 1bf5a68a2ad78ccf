#pragma once
// Private to common/ (mesh.cpp, range_scan.cpp): a PLY header parser, a body cursor and the
// little-endian writers. Hand-written instead of tinyply/happly because the capture path needs
// Status returns (no exceptions), errors that name the file and the line or element, and every
// declared count checked against the bytes actually present before anything is reserved.
#include <cstdint>
#include <cstring>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace er::ply {

enum class Type : std::uint8_t {
  kInt8,
  kUInt8,
  kInt16,
  kUInt16,
  kInt32,
  kUInt32,
  kFloat32,
  kFloat64
};

std::size_t TypeSize(Type t);
bool IsInteger(Type t);
// The largest value of an unsigned integer type (for scaling colours); 1 for float types.
double UnitScale(Type t);

struct Property {
  std::string name;
  Type type = Type::kFloat32;  // the value type; the item type of a list
  bool is_list = false;
  Type count_type = Type::kUInt8;  // lists only
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
  int header_line = 0;  // where "element ..." stands, for messages

  // Index of the first property with one of these names, -1 when none.
  int Find(std::initializer_list<std::string_view> names) const;
};

enum class Format { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct Header {
  Format format = Format::kAscii;
  std::vector<Element> elements;
  std::vector<std::string> comments;
  std::vector<std::string> obj_info;  // the text after "obj_info "
  std::size_t body_offset = 0;        // first byte after the end_header line
  int body_line = 1;                  // 1-based line number of the first body line

  // Index of the element with this name, -1 when none.
  int Find(std::string_view name) const;
};

// Checks the magic, the format, every keyword and type, and that all declared items fit in the
// bytes after the header at their smallest size, so callers may reserve `count` items.
Status ParseHeader(std::span<const std::uint8_t> bytes, const std::string& name, Header& out);

// Walks the body in file order: call Read `count` times for each element in header order (or
// Skip the element).
class BodyReader {
 public:
  BodyReader(std::span<const std::uint8_t> bytes, const Header& header, const std::string& name);

  // One item of `element`. scalars[i] receives property i (a list property receives its length);
  // the list property `list_prop` (-1 for none) is stored in *list, other lists are skipped.
  Status Read(const Element& element, std::uint64_t item, double* scalars, int list_prop,
              std::vector<double>* list);
  Status Skip(const Element& element);

  // "<name>: line 12" (ASCII) or "<name>: element vertex item 7" (binary), for callers' checks.
  std::string Where(const Element& element, std::uint64_t item) const;

 private:
  Status Value(const Element& element, std::uint64_t item, const Property& prop, Type type,
               double& out);
  Status Token(std::string_view& token);

  std::span<const std::uint8_t> bytes_;
  const Header& header_;
  const std::string& name_;
  std::size_t pos_ = 0;
  int line_ = 1;
};

// Little-endian writers for the binary bodies we produce.
void PutU8(std::vector<std::uint8_t>& out, std::uint8_t v);
void PutI32(std::vector<std::uint8_t>& out, std::int32_t v);
void PutF32(std::vector<std::uint8_t>& out, float v);
void PutText(std::vector<std::uint8_t>& out, std::string_view text);

}  // namespace er::ply

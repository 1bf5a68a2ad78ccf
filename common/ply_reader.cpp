// The PLY header parser and body cursor behind mesh.cpp and range_scan.cpp (see ply_format.h).
#include <bit>
#include <charconv>
#include <cmath>
#include <limits>

#include "common/ply_format.h"

namespace er::ply {
namespace {

constexpr std::uint64_t kSaturated = std::numeric_limits<std::uint64_t>::max();

bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

std::vector<std::string_view> SplitWords(std::string_view line) {
  std::vector<std::string_view> words;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && IsSpace(line[i])) ++i;
    std::size_t j = i;
    while (j < line.size() && !IsSpace(line[j])) ++j;
    if (j > i) words.push_back(line.substr(i, j - i));
    i = j;
  }
  return words;
}

bool ParseType(std::string_view s, Type& t) {
  struct Name {
    std::string_view a, b;
    Type t;
  };
  static constexpr Name kNames[] = {
      {"char", "int8", Type::kInt8},        {"uchar", "uint8", Type::kUInt8},
      {"short", "int16", Type::kInt16},     {"ushort", "uint16", Type::kUInt16},
      {"int", "int32", Type::kInt32},       {"uint", "uint32", Type::kUInt32},
      {"float", "float32", Type::kFloat32}, {"double", "float64", Type::kFloat64},
  };
  for (const Name& n : kNames) {
    if (s == n.a || s == n.b) {
      t = n.t;
      return true;
    }
  }
  return false;
}

// Saturating a * b + c, so absurd counts compare as "too large" instead of wrapping.
std::uint64_t MulAdd(std::uint64_t a, std::uint64_t b, std::uint64_t c) {
  if (b != 0 && a > (kSaturated - c) / b) return kSaturated;
  return a * b + c;
}

std::string Quote(std::string_view token) {
  constexpr std::size_t kMax = 24;
  std::string q(1, '\'');
  q.append(token.substr(0, kMax));
  if (token.size() > kMax) q.append("...");
  q.push_back('\'');
  return q;
}

bool ParseDouble(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  auto [p, ec] = std::from_chars(token.data(), token.data() + token.size(), out);
  return ec == std::errc() && p == token.data() + token.size();
}

bool ParseInteger(std::string_view token, double& out) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  std::int64_t v = 0;
  auto [p, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
  if (ec == std::errc() && p == token.data() + token.size()) {
    out = static_cast<double>(v);
    return true;
  }
  // Some writers print integers as "3.0"; take them when they are whole.
  double d = 0;
  if (ParseDouble(token, d) && std::isfinite(d) && d == std::floor(d)) {
    out = d;
    return true;
  }
  return false;
}

bool InRange(Type t, double v) {
  switch (t) {
    case Type::kInt8:
      return v >= -128 && v <= 127;
    case Type::kUInt8:
      return v >= 0 && v <= 255;
    case Type::kInt16:
      return v >= -32768 && v <= 32767;
    case Type::kUInt16:
      return v >= 0 && v <= 65535;
    case Type::kInt32:
      return v >= -2147483648.0 && v <= 2147483647.0;
    case Type::kUInt32:
      return v >= 0 && v <= 4294967295.0;
    case Type::kFloat32:
    case Type::kFloat64:
      return true;
  }
  return false;
}

template <typename T>
double Load(const std::uint8_t* p, bool swap) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  T v;
  std::memcpy(&v, b, sizeof(T));
  return static_cast<double>(v);
}

double LoadBinary(Type t, const std::uint8_t* p, bool swap) {
  switch (t) {
    case Type::kInt8:
      return Load<std::int8_t>(p, swap);
    case Type::kUInt8:
      return Load<std::uint8_t>(p, swap);
    case Type::kInt16:
      return Load<std::int16_t>(p, swap);
    case Type::kUInt16:
      return Load<std::uint16_t>(p, swap);
    case Type::kInt32:
      return Load<std::int32_t>(p, swap);
    case Type::kUInt32:
      return Load<std::uint32_t>(p, swap);
    case Type::kFloat32:
      return Load<float>(p, swap);
    case Type::kFloat64:
      return Load<double>(p, swap);
  }
  return 0;
}

template <typename T>
void PutRaw(std::vector<std::uint8_t>& out, T v) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if constexpr (std::endian::native == std::endian::big) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  out.insert(out.end(), b, b + sizeof(T));
}

}  // namespace

std::size_t TypeSize(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUInt8:
      return 1;
    case Type::kInt16:
    case Type::kUInt16:
      return 2;
    case Type::kInt32:
    case Type::kUInt32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

bool IsInteger(Type t) { return t != Type::kFloat32 && t != Type::kFloat64; }

double UnitScale(Type t) {
  switch (t) {
    case Type::kUInt8:
      return 255.0;
    case Type::kUInt16:
      return 65535.0;
    case Type::kUInt32:
      return 4294967295.0;
    case Type::kInt8:
      return 127.0;
    case Type::kInt16:
      return 32767.0;
    case Type::kInt32:
      return 2147483647.0;
    default:
      return 1.0;
  }
}

int Element::Find(std::initializer_list<std::string_view> names) const {
  for (std::string_view n : names) {
    for (std::size_t i = 0; i < properties.size(); ++i) {
      if (properties[i].name == n) return static_cast<int>(i);
    }
  }
  return -1;
}

int Header::Find(std::string_view name) const {
  for (std::size_t i = 0; i < elements.size(); ++i) {
    if (elements[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Status ParseHeader(std::span<const std::uint8_t> bytes, const std::string& name, Header& out) {
  out = Header{};
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  auto bad = [&](Code code, int line, const std::string& what) {
    return Status(code, name + ": line " + std::to_string(line) + ": " + what);
  };
  if (text.substr(0, 4) != "ply\n" && text.substr(0, 5) != "ply\r\n") {
    return Status(Code::kDataLoss, name + ": not a PLY file (bad magic)");
  }
  std::size_t pos = 0;
  int line_no = 0;
  bool have_format = false;
  bool ended = false;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    const bool last = nl == std::string_view::npos;
    std::string_view line = text.substr(pos, last ? std::string_view::npos : nl - pos);
    pos = last ? text.size() : nl + 1;
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (line_no == 1) continue;  // the magic, checked above
    const std::vector<std::string_view> w = SplitWords(line);
    if (w.empty()) continue;
    const std::string_view key = w[0];
    if (key == "end_header") {
      ended = true;
      break;
    } else if (key == "comment") {
      out.comments.emplace_back(line.size() > 8 ? line.substr(8) : std::string_view());
    } else if (key == "obj_info") {
      out.obj_info.emplace_back(line.size() > 9 ? line.substr(9) : std::string_view());
    } else if (key == "format") {
      if (w.size() != 3)
        return bad(Code::kDataLoss, line_no, "format line needs a format and a version");
      if (w[1] == "ascii") {
        out.format = Format::kAscii;
      } else if (w[1] == "binary_little_endian") {
        out.format = Format::kBinaryLittleEndian;
      } else if (w[1] == "binary_big_endian") {
        out.format = Format::kBinaryBigEndian;
      } else {
        return bad(Code::kUnsupported, line_no, "unsupported format " + Quote(w[1]));
      }
      if (w[2] != "1.0" && w[2] != "1") {
        return bad(Code::kUnsupported, line_no, "unsupported PLY version " + Quote(w[2]));
      }
      have_format = true;
    } else if (key == "element") {
      if (w.size() != 3)
        return bad(Code::kDataLoss, line_no, "element line needs a name and a count");
      Element e;
      e.name = std::string(w[1]);
      e.header_line = line_no;
      auto [p, ec] = std::from_chars(w[2].data(), w[2].data() + w[2].size(), e.count);
      if (ec != std::errc() || p != w[2].data() + w[2].size()) {
        return bad(Code::kDataLoss, line_no, "bad count " + Quote(w[2]) + " for element " + e.name);
      }
      out.elements.push_back(std::move(e));
    } else if (key == "property") {
      if (out.elements.empty()) return bad(Code::kDataLoss, line_no, "property before any element");
      Property prop;
      if (w.size() == 5 && w[1] == "list") {
        prop.is_list = true;
        if (!ParseType(w[2], prop.count_type) || !IsInteger(prop.count_type)) {
          return bad(Code::kDataLoss, line_no, "bad list count type " + Quote(w[2]));
        }
        if (!ParseType(w[3], prop.type))
          return bad(Code::kDataLoss, line_no, "unknown type " + Quote(w[3]));
        prop.name = std::string(w[4]);
      } else if (w.size() == 3 && w[1] != "list") {
        if (!ParseType(w[1], prop.type))
          return bad(Code::kDataLoss, line_no, "unknown type " + Quote(w[1]));
        prop.name = std::string(w[2]);
      } else {
        return bad(Code::kDataLoss, line_no, "malformed property line");
      }
      out.elements.back().properties.push_back(std::move(prop));
    } else {
      return bad(Code::kDataLoss, line_no, "unknown header keyword " + Quote(key));
    }
  }
  if (!ended) return Status(Code::kDataLoss, name + ": header has no end_header line (truncated?)");
  if (!have_format) return Status(Code::kDataLoss, name + ": header has no format line");
  out.body_offset = pos;
  out.body_line = line_no + 1;

  // Every item takes some bytes: binary the fixed scalars and list counts, ASCII one character
  // and one separator per value. A count that cannot fit is rejected here, before anyone
  // reserves memory for it.
  const std::uint64_t available = bytes.size() - pos;
  std::uint64_t need = 0;
  for (const Element& e : out.elements) {
    std::uint64_t item = 0;
    for (const Property& p : e.properties) {
      item += out.format == Format::kAscii ? 2 : TypeSize(p.is_list ? p.count_type : p.type);
    }
    need = MulAdd(e.count, item, need);
    const std::uint64_t slack = out.format == Format::kAscii ? 1 : 0;  // last value, no separator
    if (need > available + slack) {
      return bad(Code::kDataLoss, e.header_line,
                 "element " + e.name + " declares " + std::to_string(e.count) +
                     " items, more than the " + std::to_string(available) +
                     " bytes after the header can hold (truncated file or bad count)");
    }
  }
  return Status::Ok();
}

BodyReader::BodyReader(std::span<const std::uint8_t> bytes, const Header& header,
                       const std::string& name)
    : bytes_(bytes),
      header_(header),
      name_(name),
      pos_(header.body_offset),
      line_(header.body_line) {}

std::string BodyReader::Where(const Element& element, std::uint64_t item) const {
  const std::string what = "element " + element.name + " item " + std::to_string(item) + " of " +
                           std::to_string(element.count);
  if (header_.format == Format::kAscii) {
    return name_ + ": line " + std::to_string(line_) + " (" + what + ")";
  }
  return name_ + ": " + what + " (byte " + std::to_string(pos_) + ")";
}

Status BodyReader::Token(std::string_view& token) {
  const char* s = reinterpret_cast<const char*>(bytes_.data());
  while (pos_ < bytes_.size() && IsSpace(s[pos_])) {
    if (s[pos_] == '\n') ++line_;
    ++pos_;
  }
  if (pos_ >= bytes_.size()) return Status(Code::kDataLoss, "file ends early (truncated)");
  std::size_t end = pos_;
  while (end < bytes_.size() && !IsSpace(s[end])) ++end;
  token = std::string_view(s + pos_, end - pos_);
  pos_ = end;
  return Status::Ok();
}

Status BodyReader::Value(const Element& element, std::uint64_t item, const Property& prop,
                         Type type, double& out) {
  if (header_.format == Format::kAscii) {
    std::string_view token;
    Status s = Token(token);
    if (!s.ok()) return Status(s.code(), Where(element, item) + ": " + s.message());
    const bool parsed = IsInteger(type) ? ParseInteger(token, out) : ParseDouble(token, out);
    if (!parsed) {
      return Status(Code::kDataLoss, Where(element, item) + ": expected a number for property " +
                                         prop.name + ", got " + Quote(token));
    }
    if (!InRange(type, out)) {
      return Status(Code::kDataLoss, Where(element, item) + ": value " + Quote(token) +
                                         " out of range for property " + prop.name);
    }
    return Status::Ok();
  }
  const std::size_t size = TypeSize(type);
  if (bytes_.size() - pos_ < size) {
    return Status(Code::kDataLoss, Where(element, item) + ": file ends early (truncated)");
  }
  const bool swap =
      (header_.format == Format::kBinaryBigEndian) != (std::endian::native == std::endian::big);
  out = LoadBinary(type, bytes_.data() + pos_, swap);
  pos_ += size;
  return Status::Ok();
}

Status BodyReader::Read(const Element& element, std::uint64_t item, double* scalars, int list_prop,
                        std::vector<double>* list) {
  for (std::size_t i = 0; i < element.properties.size(); ++i) {
    const Property& p = element.properties[i];
    double v = 0;
    ER_RETURN_IF_ERROR(Value(element, item, p, p.is_list ? p.count_type : p.type, v));
    scalars[i] = v;
    if (!p.is_list) continue;
    if (v < 0) {
      return Status(Code::kDataLoss, Where(element, item) + ": negative list length for " + p.name);
    }
    const std::uint64_t n = static_cast<std::uint64_t>(v);
    const std::uint64_t left = bytes_.size() - pos_;
    const bool ascii = header_.format == Format::kAscii;
    // Checked before the loop, so a bad length fails at once instead of after reading junk.
    if ((ascii ? MulAdd(n, 2, 0) > left + 1 : MulAdd(n, TypeSize(p.type), 0) > left)) {
      return Status(Code::kDataLoss, Where(element, item) + ": list " + p.name + " of length " +
                                         std::to_string(n) +
                                         " runs past the end of the file (truncated)");
    }
    const bool keep = static_cast<int>(i) == list_prop && list != nullptr;
    if (keep) list->clear();
    if (!ascii && !keep) {
      pos_ += n * TypeSize(p.type);
      continue;
    }
    for (std::uint64_t k = 0; k < n; ++k) {
      double x = 0;
      ER_RETURN_IF_ERROR(Value(element, item, p, p.type, x));
      if (keep) list->push_back(x);
    }
  }
  return Status::Ok();
}

Status BodyReader::Skip(const Element& element) {
  if (element.properties.empty()) return Status::Ok();
  bool fixed = header_.format != Format::kAscii;
  std::uint64_t stride = 0;
  for (const Property& p : element.properties) {
    if (p.is_list) fixed = false;
    stride += TypeSize(p.type);
  }
  if (fixed) {
    const std::uint64_t size = MulAdd(element.count, stride, 0);
    if (size > bytes_.size() - pos_) {
      const std::uint64_t whole = (bytes_.size() - pos_) / stride;
      pos_ += whole * stride;
      return Status(Code::kDataLoss, Where(element, whole) + ": file ends early (truncated)");
    }
    pos_ += size;
    return Status::Ok();
  }
  std::vector<double> scratch(element.properties.size());
  for (std::uint64_t i = 0; i < element.count; ++i) {
    ER_RETURN_IF_ERROR(Read(element, i, scratch.data(), -1, nullptr));
  }
  return Status::Ok();
}

void PutU8(std::vector<std::uint8_t>& out, std::uint8_t v) { out.push_back(v); }
void PutI32(std::vector<std::uint8_t>& out, std::int32_t v) { PutRaw(out, v); }
void PutF32(std::vector<std::uint8_t>& out, float v) { PutRaw(out, v); }
void PutText(std::vector<std::uint8_t>& out, std::string_view text) {
  out.insert(out.end(), text.begin(), text.end());
}

}  // namespace er::ply

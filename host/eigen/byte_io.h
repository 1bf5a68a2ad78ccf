#pragma once
// Little-endian append and bounds-checked read of plain values, for the model file. Written here
// because the format is a handful of fixed fields and arrays; a serialisation library would add
// a schema language for no gain. The reader throws er::Error naming the file and the field.
#include <bit>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "common/status.h"

namespace er {

static_assert(std::endian::native == std::endian::little, "byte_io assumes a little-endian host");

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  template <typename T>
  void Put(T v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);  
    out_.insert(out_.end(), p, p + sizeof(T));
  }
  template <typename T>
  void PutArray(std::span<const T> v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
    out_.insert(out_.end(), p, p + v.size_bytes());
  }
  // LEB128: 7 bits a byte, low first, high bit set on every byte but the last.
  void PutVarint(std::uint64_t v) {
    while (v >= 0x80) {
      out_.push_back(static_cast<std::uint8_t>(v | 0x80));
      v >>= 7;
    }
    out_.push_back(static_cast<std::uint8_t>(v));
  }

 private:
  std::vector<std::uint8_t>& out_;
};

class ByteReader {
 public:
  ByteReader(std::span<const std::uint8_t> bytes, std::string name)
      : bytes_(bytes), name_(std::move(name)) {}
  std::size_t remaining() const { return bytes_.size() - pos_; }
  std::size_t position() const { return pos_; }
  // Throws unless `count` items of `size` bytes are left; overflow-safe.
  void Need(std::uint64_t count, std::uint64_t size, const char* what) const {
    if (size != 0 && count > remaining() / size)
      throw Error(name_ + ": truncated body: " + what + " needs " + std::to_string(count) + " x " +
                      std::to_string(size) + " bytes at offset " + std::to_string(pos_) +
                      ", only " + std::to_string(remaining()) + " left",
                  Code::kDataLoss);
  }
  template <typename T>
  T Get(const char* what) {
    Need(1, sizeof(T), what);
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return v;
  }
  // A LEB128 value of at most `max`; a longer or larger one is corrupt.
  std::uint64_t GetVarint(const char* what, std::uint64_t max = 0xffffffffu) {
    std::uint64_t v = 0;
    for (int shift = 0;; shift += 7) {
      if (shift > 63) Fail(what, "varint longer than 10 bytes");
      const std::uint64_t b = Get<std::uint8_t>(what);
      v |= (b & 0x7f) << shift;
      if ((b & 0x80) == 0) break;
    }
    if (v > max) Fail(what, "value " + std::to_string(v) + " exceeds " + std::to_string(max));
    return v;
  }
  [[noreturn]] void Fail(const char* what, const std::string& why) const {
    throw Error(name_ + ": " + what + ": " + why + " at offset " + std::to_string(pos_), Code::kDataLoss);
  }
  template <typename T>
  void GetArray(T* dst, std::uint64_t count, const char* what) {
    Need(count, sizeof(T), what);
    std::memcpy(dst, bytes_.data() + pos_, count * sizeof(T));
    pos_ += count * sizeof(T);
  }

 private:
  std::span<const std::uint8_t> bytes_;
  std::string name_;
  std::size_t pos_ = 0;
};

}  // namespace er

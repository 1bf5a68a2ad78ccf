#include "common/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <atomic>

namespace er {
namespace {

Status Errno(const std::string& what, const std::string& path) {
  return {Code::kIo, path + ": " + what + ": " + std::strerror(errno)};
}

Status WriteAll(int fd, const std::uint8_t* p, std::size_t n, const std::string& path) {
  while (n > 0) {
    ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return Errno("write", path);
    }
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return Status::Ok();
}

Status SyncDir(const std::string& dir) {
  int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return Errno("open folder", dir);
  int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0) return Errno("fsync folder", dir);
  return Status::Ok();
}

}  // namespace

Status WriteFileAtomic(const std::string& path, std::span<const std::uint8_t> a,
                       std::span<const std::uint8_t> b) {
  static std::atomic<unsigned> counter{0};
  const std::string tmp = path + ".tmp." + std::to_string(::getpid()) + "." +
                          std::to_string(counter.fetch_add(1));
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("create", tmp);
  Status s = WriteAll(fd, a.data(), a.size(), tmp);
  if (s.ok()) s = WriteAll(fd, b.data(), b.size(), tmp);
  if (s.ok() && ::fsync(fd) != 0) s = Errno("fsync", tmp);
  if (::close(fd) != 0 && s.ok()) s = Errno("close", tmp);
  if (s.ok() && ::rename(tmp.c_str(), path.c_str()) != 0) s = Errno("rename", path);
  if (!s.ok()) {
    ::unlink(tmp.c_str());
    return s;
  }
  return SyncDir(std::filesystem::path(path).parent_path().string());
}

Status WriteFileAtomic(const std::string& path, std::span<const std::uint8_t> bytes) {
  return WriteFileAtomic(path, bytes, {});
}

Status WriteFileAtomic(const std::string& path, const std::string& text) {
  return WriteFileAtomic(
      path, std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()),
                                          text.size()));
}

Status ReadFile(const std::string& path, std::string& out) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return {Code::kNotFound, path + ": cannot open"};
  const std::streamoff size = in.tellg();
  if (size < 0) return {Code::kIo, path + ": cannot tell its size"};
  out.resize(static_cast<std::size_t>(size));
  in.seekg(0);
  if (!in.read(out.data(), size)) return {Code::kIo, path + ": read failed"};
  return Status::Ok();
}

Status AppendLineDurable(const std::string& path, const std::string& line) {
  int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("open", path);
  std::string text = line + "\n";
  Status s = WriteAll(fd, reinterpret_cast<const std::uint8_t*>(text.data()), text.size(), path);
  if (s.ok() && ::fdatasync(fd) != 0) s = Errno("fdatasync", path);
  ::close(fd);
  return s;
}

Status MakeDirs(const std::string& path) {
  std::error_code ec;
  const bool created = std::filesystem::create_directories(path, ec);
  if (ec) return {Code::kIo, path + ": cannot create folder: " + ec.message()};
  if (created) {
    auto parent = std::filesystem::path(path).lexically_normal().parent_path();
    return SyncDir(parent.empty() ? "." : parent.string());
  }
  return Status::Ok();
}

}  // namespace er

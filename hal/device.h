#pragma once
// What every device kind shares: a name for tags and logs, and optional attachments (files the
// device wants recorded with the capture; the simulated devices record their ground truth so).
#include <cstdint>
#include <string>
#include <vector>

namespace er::hal {

struct Attachment {
  std::string name;                 // relative path in the dataset, e.g. "ground_truth/mesh.ply"
  std::vector<std::uint8_t> bytes;
};

class Device {
 public:
  virtual ~Device() = default;
  virtual std::string Name() const = 0;
  // Files to record at the end of a session; most devices have none.
  virtual std::vector<Attachment> Attachments() { return {}; }
};

}  // namespace er::hal

#pragma once
// Category logging over spdlog: one named logger per subsystem ("seq", "uplink", "sim", ...),
// levels set at run time by --log-level or ER_LOG ("info", or "uplink=debug,sim=warn").
#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace er {

// The logger of a category, created on first use; all share one stderr sink.
std::shared_ptr<spdlog::logger> Log(const std::string& category);

// "info" sets every category; "uplink=debug,seq=trace" sets some. Returns false on a bad spec.
bool SetLogLevels(const std::string& spec);

}  // namespace er

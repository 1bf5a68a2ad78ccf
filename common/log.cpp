#include "common/log.h"

#include <cstdlib>
#include <map>
#include <mutex>
#include <sstream>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace er {
namespace {

struct Registry {
  std::mutex mu;
  spdlog::sink_ptr sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  spdlog::level::level_enum default_level = spdlog::level::info;
  std::map<std::string, spdlog::level::level_enum> levels;
  std::map<std::string, std::shared_ptr<spdlog::logger>> loggers;
  Registry() {
    if (const char* env = std::getenv("ER_LOG")) {
      // Parsed without the lock held by the caller: Registry is built once.
      std::string spec(env);
      std::stringstream ss(spec);
      std::string item;
      while (std::getline(ss, item, ',')) {
        auto eq = item.find('=');
        if (eq == std::string::npos) {
          default_level = spdlog::level::from_str(item);
        } else {
          levels[item.substr(0, eq)] = spdlog::level::from_str(item.substr(eq + 1));
        }
      }
    }
  }
};

Registry& Reg() {
  static Registry reg;
  return reg;
}

bool ParseLevel(const std::string& s, spdlog::level::level_enum& out) {
  static const char* names[] = {"trace", "debug", "info", "warn", "error", "critical", "off"};
  for (int i = 0; i < 7; ++i) {
    if (s == names[i]) {
      out = static_cast<spdlog::level::level_enum>(i);
      return true;
    }
  }
  return false;
}

}  // namespace

std::shared_ptr<spdlog::logger> Log(const std::string& category) {
  Registry& reg = Reg();
  std::lock_guard<std::mutex> lock(reg.mu);
  auto it = reg.loggers.find(category);
  if (it != reg.loggers.end()) return it->second;
  auto logger = std::make_shared<spdlog::logger>(category, reg.sink);
  logger->set_pattern("%H:%M:%S.%e %^%-5l%$ [%n] %v");
  auto lv = reg.levels.find(category);
  logger->set_level(lv != reg.levels.end() ? lv->second : reg.default_level);
  reg.loggers[category] = logger;
  return logger;
}

bool SetLogLevels(const std::string& spec) {
  Registry& reg = Reg();
  std::lock_guard<std::mutex> lock(reg.mu);
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    auto eq = item.find('=');
    spdlog::level::level_enum level;
    if (eq == std::string::npos) {
      if (!ParseLevel(item, level)) return false;
      reg.default_level = level;
      reg.levels.clear();
      for (auto& [name, logger] : reg.loggers) logger->set_level(level);
    } else {
      if (!ParseLevel(item.substr(eq + 1), level)) return false;
      std::string name = item.substr(0, eq);
      reg.levels[name] = level;
      auto it = reg.loggers.find(name);
      if (it != reg.loggers.end()) it->second->set_level(level);
    }
  }
  return true;
}

}  // namespace er

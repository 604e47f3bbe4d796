#pragma once
// Process-wide logging for rivetd: spdlog to stderr, as text or as one JSON object per line
// (for log collectors on the line). Log with spdlog::info("event key={}", value).
#include <string>

namespace rivet::server {

// Throws std::invalid_argument for an unknown level or format.
void ConfigureLogging(const std::string& level, const std::string& format);

}  // namespace rivet::server

// What storage/repository.h declares besides the interface, written once for both backends: the
// replay rule, the frame sources' names, the options' check, and what a PostgreSQL URI is.
#include "storage/repository.h"

#include <algorithm>

#include "core/util/error.h"

namespace rivet::storage {

const char* FrameSourceName(FrameSource source) {
  switch (source) {
    case FrameSource::kRequest: return "request";
    case FrameSource::kCamera: return "camera";
    case FrameSource::kUnknown: break;
  }
  return "unknown";
}

FrameSource ParseFrameSource(const std::string& text) {
  for (const FrameSource source : {FrameSource::kUnknown, FrameSource::kRequest, FrameSource::kCamera}) {
    if (text == FrameSourceName(source)) return source;
  }
  throw std::invalid_argument("frame source " + core::Quoted(text) + " must be unknown, request or camera");
}

std::string ReplayMismatch(const MeasurementRecord& stored, const MeasurementRecord& retry) {
  const auto differs = [](const char* field, const std::string& a, const std::string& b) {
    return a == b ? std::string() : std::string(field) + " " + core::Quoted(a) + " vs " + core::Quoted(b);
  };
  const bool same_frame_needed = retry.frame_source == FrameSource::kRequest;
  for (const std::string& difference :
       {same_frame_needed ? differs("image_sha256", stored.image_sha256, retry.image_sha256) : std::string(),
        differs("part_number", stored.context.part_number, retry.context.part_number),
        differs("aircraft_serial", stored.context.aircraft_serial, retry.context.aircraft_serial),
        differs("rivet_id", stored.context.rivet_id, retry.context.rivet_id),
        differs("device_id", stored.context.device_id, retry.context.device_id)}) {
    if (!difference.empty()) return difference;
  }
  return {};
}

std::string RepositoryOptions::Check() const {
  if (busy_timeout_ms < 0) return "busy_timeout_ms must be >= 0";
  if (max_connections < 1 || max_connections > 64) return "max_connections must be within 1..64";
  return {};
}

bool IsPostgresUri(const std::string& database) {
  return database.starts_with("postgresql://") || database.starts_with("postgres://");
}

std::string RedactedPostgresUri(const std::string& uri) {
  if (!IsPostgresUri(uri)) return uri;
  std::string redacted = uri;
  // scheme://user:password@host...: the password of the authority.
  const std::size_t authority = redacted.find("://") + 3;
  const std::size_t at = redacted.find('@', authority);
  const std::size_t end = redacted.find_first_of("/?", authority);
  if (at != std::string::npos && (end == std::string::npos || at < end)) {
    const std::size_t colon = redacted.find(':', authority);
    if (colon != std::string::npos && colon < at) redacted.replace(colon + 1, at - colon - 1, "***");
  }
  // ...?password=...: the parameter.
  for (std::size_t key = redacted.find("password="); key != std::string::npos;
       key = redacted.find("password=", key + 1)) {
    const std::size_t value = key + 9;
    const std::size_t stop = std::min(redacted.find('&', value), redacted.size());
    redacted.replace(value, stop - value, "***");
  }
  return redacted;
}

}  // namespace rivet::storage

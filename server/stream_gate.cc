#include "server/stream_gate.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/util/error.h"
#include "server/logging.h"
#include "server/status.h"

namespace rivet::server {
namespace {

using Clock = std::chrono::steady_clock;

// How often the watchdog looks for overdue streams; a stream may outlive its bound by this much.
constexpr auto kWatchInterval = std::chrono::milliseconds(250);
// Weight of the latest stream in the mean stream time (the retry hint).
constexpr double kStreamTimeWeight = 0.2;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

std::string StreamOptions::Check() const {
  const auto outside = [](int value, int low, int high) { return value < low || value > high; };
  if (outside(max_streams_per_caller, 1, 1024)) {
    return "--max-streams-per-caller " + std::to_string(max_streams_per_caller) +
           " must be between 1 and 1024";
  }
  if (outside(max_streams_total, max_streams_per_caller, 65536)) {
    return "--max-streams " + std::to_string(max_streams_total) +
           " must be between --max-streams-per-caller and 65536";
  }
  if (outside(max_write_wait_ms, 100, 3600000)) {
    return "--stream-write-wait-ms " + std::to_string(max_write_wait_ms) + " must be between 100 and 3600000";
  }
  if (outside(max_stream_ms, 1000, 86400000)) {
    return "--max-stream-ms " + std::to_string(max_stream_ms) + " must be between 1000 and 86400000";
  }
  if (outside(page_records, 1, 1000)) {
    return "stream page_records " + std::to_string(page_records) + " must be between 1 and 1000";
  }
  return {};
}

StreamGate::StreamGate(const StreamOptions& options) : options_(options) {
  watchdog_ = std::thread([this] { Watch(); });
}

StreamGate::~StreamGate() {
  {
    const std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  stop_.notify_all();
  watchdog_.join();
}

StreamGate::Stream::Stream(StreamGate* gate, grpc::CallbackServerContext* context, std::string caller)
    : gate_(gate), context_(context), caller_(std::move(caller)), opened_at_(Clock::now()) {}

void StreamGate::Stream::WriteStarted() {
  const std::lock_guard lock(mutex_);
  writing_ = true;
  write_started_at_ = Clock::now();
}

void StreamGate::Stream::WriteDone() {
  const std::lock_guard lock(mutex_);
  writing_ = false;
}

void StreamGate::Stream::Close() {
  {
    const std::lock_guard lock(mutex_);
    if (context_ == nullptr) return;
    context_ = nullptr;
  }
  gate_->Closed(shared_from_this());
}

bool StreamGate::Stream::CancelIfOverdue(Clock::time_point now) {
  const std::lock_guard lock(mutex_);
  if (context_ == nullptr || cancelled_) return false;
  const auto limit = [](int ms) { return std::chrono::milliseconds(ms); };
  const bool too_long = now - opened_at_ > limit(gate_->options_.max_stream_ms);
  const bool unread = writing_ && now - write_started_at_ > limit(gate_->options_.max_write_wait_ms);
  if (!too_long && !unread) return false;
  cancelled_ = true;
  spdlog::warn("stream of {} cancelled: {}", LogQuoted(caller_),
               unread ? "its client left a record unread for more than " +
                            std::to_string(gate_->options_.max_write_wait_ms) + " ms (--stream-write-wait-ms)"
                      : "it lasted more than " + std::to_string(gate_->options_.max_stream_ms) +
                            " ms (--max-stream-ms)");
  context_->TryCancel();  // may close this stream on this thread (the mutex is recursive)
  return true;
}

std::shared_ptr<StreamGate::Stream> StreamGate::Open(grpc::CallbackServerContext* context,
                                                     const std::string& caller, const char* rpc) {
  const std::lock_guard lock(mutex_);
  const int held = per_caller_[caller];
  const bool caller_full = held >= options_.max_streams_per_caller;
  if (caller_full || static_cast<int>(streams_.size()) >= options_.max_streams_total) {
    if (held == 0) per_caller_.erase(caller);
    const int retry_after_ms = RetryAfterMsLocked();
    context->AddTrailingMetadata("retry-after-ms", std::to_string(retry_after_ms));
    const std::string why = caller_full
                                ? core::Quoted(caller) + " holds " + std::to_string(held) +
                                      " open streams, the most one caller may (--max-streams-per-caller)"
                                : "the server holds " + std::to_string(streams_.size()) +
                                      " open streams, the most it serves at once (--max-streams)";
    throw StatusError(grpc::StatusCode::RESOURCE_EXHAUSTED,
                      std::string(rpc) + " refused: " + why +
                          "; read or close a stream first, or retry after about " +
                          std::to_string(retry_after_ms) + " ms");
  }
  std::shared_ptr<Stream> stream(new Stream(this, context, caller));
  streams_.insert(stream);
  ++per_caller_[caller];
  return stream;
}

void StreamGate::Closed(const std::shared_ptr<Stream>& stream) {
  const std::lock_guard lock(mutex_);
  if (streams_.erase(stream) == 0) return;
  if (--per_caller_[stream->caller_] <= 0) per_caller_.erase(stream->caller_);
  mean_stream_ms_ += kStreamTimeWeight * (MillisecondsSince(stream->opened_at_) - mean_stream_ms_);
}

void StreamGate::Watch() {
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    stop_.wait_for(lock, kWatchInterval);
    if (stopping_) break;
    const std::vector<std::shared_ptr<Stream>> open(streams_.begin(), streams_.end());
    lock.unlock();
    const Clock::time_point now = Clock::now();
    for (const std::shared_ptr<Stream>& stream : open) stream->CancelIfOverdue(now);
    lock.lock();
  }
}

int StreamGate::RetryAfterMsLocked() const {
  return std::max(1, static_cast<int>(std::ceil(std::min(mean_stream_ms_, double(options_.max_stream_ms)))));
}

int StreamGate::open_streams() const {
  const std::lock_guard lock(mutex_);
  return static_cast<int>(streams_.size());
}

}  // namespace rivet::server

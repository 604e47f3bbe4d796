#include "server/admission.h"

#include <algorithm>
#include <cmath>
#include <thread>

#include "server/status.h"

namespace rivet::server {
namespace {

using Clock = std::chrono::steady_clock;

// How often a waiting call looks whether its client has cancelled (gRPC has no wake-up for it).
constexpr auto kCancelPoll = std::chrono::milliseconds(50);
// Weight of the latest call in the mean service time.
constexpr double kServiceTimeWeight = 0.2;

}  // namespace

std::string AdmissionOptions::Check() const {
  if (max_in_flight < 0 || max_in_flight > 256) {
    return "--threads " + std::to_string(max_in_flight) + " must be between 0 (one per core) and 256";
  }
  if (max_queued < -1 || max_queued > 4096) {
    return "--queue " + std::to_string(max_queued) + " must be between 0 and 4096, or -1 for twice --threads";
  }
  if (max_queue_wait_ms < 0 || max_queue_wait_ms > 600000) {
    return "--queue-wait-ms " + std::to_string(max_queue_wait_ms) + " must be between 0 and 600000";
  }
  if (!(max_wait_service_times >= 0 && max_wait_service_times <= 100)) {
    return "--max-wait-service-times " + std::to_string(max_wait_service_times) +
           " must be between 0 (no bound) and 100";
  }
  return {};
}

AdmissionOptions AdmissionOptions::Resolved() const {
  AdmissionOptions resolved = *this;
  if (resolved.max_in_flight == 0) {
    resolved.max_in_flight = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  }
  if (resolved.max_queued < 0) resolved.max_queued = 2 * resolved.max_in_flight;
  return resolved;
}

AdmissionController::AdmissionController(const AdmissionOptions& options) : options_(options.Resolved()) {}

AdmissionController::Ticket::Ticket(AdmissionController* controller)
    : controller_(controller), admitted_at_(Clock::now()) {}

AdmissionController::Ticket::Ticket(Ticket&& other) noexcept
    : controller_(other.controller_), admitted_at_(other.admitted_at_) {
  other.controller_ = nullptr;
}

AdmissionController::Ticket::~Ticket() {
  if (controller_ != nullptr) controller_->Release(Clock::now() - admitted_at_);
}

AdmissionController::Ticket AdmissionController::Admit(grpc::ServerContext* context, const char* rpc) {
  std::unique_lock lock(mutex_);
  if (in_flight_ < options_.max_in_flight && waiting_.empty()) {
    ++in_flight_;
    return Ticket(this);
  }
  const double target_ms = CheckRoomLocked(context, rpc);
  return Wait(context, rpc, target_ms, lock);
}

void AdmissionController::RefuseIfFull(grpc::ServerContext* context, const char* rpc) const {
  const std::lock_guard lock(mutex_);
  if (in_flight_ < options_.max_in_flight && waiting_.empty()) return;
  CheckRoomLocked(context, rpc);
}

double AdmissionController::CheckRoomLocked(grpc::ServerContext* context, const char* rpc) const {
  if (static_cast<int>(waiting_.size()) >= options_.max_queued) {
    RefuseLocked(context, rpc,
                 "the server is at capacity (" + LoadLocked() + ", the most that may wait: --queue)");
  }
  const double target_ms = WaitTargetMsLocked();
  if (const double expected_ms = ExpectedWaitMsLocked(); expected_ms > target_ms) {
    RefuseLocked(context, rpc,
                 "the server is at capacity (" + LoadLocked() + "): this call would wait about " +
                     std::to_string(static_cast<int>(std::ceil(expected_ms))) + " ms, longer than the " +
                     std::to_string(static_cast<int>(target_ms)) + " ms an admitted call may wait");
  }
  return target_ms;
}

AdmissionController::Ticket AdmissionController::Wait(grpc::ServerContext* context, const char* rpc,
                                                      double wait_target_ms,
                                                      std::unique_lock<std::mutex>& lock) {
  Waiter waiter;
  waiting_.push_back(&waiter);
  const Clock::time_point give_up =
      Clock::now() + std::chrono::microseconds(static_cast<std::int64_t>(wait_target_ms * 1000.0));
  const auto leave = [&](grpc::StatusCode code, const std::string& message) {
    waiting_.erase(std::find(waiting_.begin(), waiting_.end(), &waiter));
    if (code == grpc::StatusCode::RESOURCE_EXHAUSTED) RefuseLocked(context, rpc, message);
    throw StatusError(code, message);
  };
  while (!waiter.granted) {
    const Clock::time_point now = Clock::now();
    if (context != nullptr && context->IsCancelled()) {
      leave(grpc::StatusCode::CANCELLED,
            std::string("the client cancelled ") + rpc + " while it waited; nothing was stored");
    }
    if (context != nullptr && context->deadline() <= std::chrono::system_clock::now()) {
      leave(grpc::StatusCode::DEADLINE_EXCEEDED,
            std::string("the deadline of ") + rpc + " passed while it waited; nothing was stored");
    }
    if (now >= give_up) {
      leave(grpc::StatusCode::RESOURCE_EXHAUSTED,
            "it waited " + std::to_string(static_cast<int>(wait_target_ms)) +
                " ms for a slot, the most an admitted call may wait (" + LoadLocked() + ")");
    }
    waiter.slot_given.wait_until(lock, std::min(give_up, now + kCancelPoll));
  }
  return Ticket(this);  // the slot Release handed over: in_flight_ already counts it
}

void AdmissionController::RefuseLocked(grpc::ServerContext* context, const char* rpc,
                                       const std::string& why) const {
  const int retry_after_ms = RetryAfterMsLocked();
  if (context != nullptr) context->AddTrailingMetadata("retry-after-ms", std::to_string(retry_after_ms));
  throw StatusError(grpc::StatusCode::RESOURCE_EXHAUSTED, std::string(rpc) + " refused: " + why +
                                                              "; nothing was stored; retry after about " +
                                                              std::to_string(retry_after_ms) + " ms");
}

void AdmissionController::Release(Clock::duration service_time) {
  const std::lock_guard lock(mutex_);
  const double ms = std::chrono::duration<double, std::milli>(service_time).count();
  mean_service_ms_ += kServiceTimeWeight * (ms - mean_service_ms_);
  if (waiting_.empty()) {
    --in_flight_;
    return;
  }
  Waiter* next = waiting_.front();  // the slot passes straight to the oldest waiting call
  waiting_.pop_front();
  next->granted = true;
  next->slot_given.notify_one();
}

double AdmissionController::WaitTargetMsLocked() const {
  const double cap_ms = options_.max_queue_wait_ms;
  if (options_.max_wait_service_times <= 0) return cap_ms;
  return std::min(cap_ms, options_.max_wait_service_times * mean_service_ms_);
}

double AdmissionController::ExpectedWaitMsLocked() const {
  // Its place in the queue, spread over the slots: the first waiting call gets the first slot
  // freed, about half a service time away when the slots started at random; each further
  // max_in_flight calls ahead add one service time.
  const double ahead = static_cast<double>(waiting_.size());
  return (0.5 + ahead / options_.max_in_flight) * mean_service_ms_;
}

int AdmissionController::RetryAfterMsLocked() const {
  const double waves =
      static_cast<double>(in_flight_ + static_cast<int>(waiting_.size())) / options_.max_in_flight;
  return std::max(1, static_cast<int>(std::ceil(waves * mean_service_ms_)));
}

std::string AdmissionController::LoadLocked() const {
  return std::to_string(in_flight_) + " of " + std::to_string(options_.max_in_flight) + " slots busy, " +
         std::to_string(waiting_.size()) + " waiting; recent mean service time " +
         std::to_string(static_cast<int>(std::lround(mean_service_ms_))) + " ms";
}

int AdmissionController::in_flight() const {
  const std::lock_guard lock(mutex_);
  return in_flight_;
}

int AdmissionController::queued() const {
  const std::lock_guard lock(mutex_);
  return static_cast<int>(waiting_.size());
}

}  // namespace rivet::server

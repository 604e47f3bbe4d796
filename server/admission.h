#pragma once
// Admission control for the calls that decode frames and run the core (Measure, Capture,
// Calibrate, GetOverlay): at most `max_in_flight` of them at once and `max_queued` waiting;
// past that a call is refused at once with RESOURCE_EXHAUSTED and a retry hint, instead of
// every caller waiting longer and the process holding more frames in memory.
//
// Why a bound and not "as many threads as gRPC has": a measurement holds about 100-200 MiB of
// planes and takes a core or two (its red and blue grids on two threads, core/pipeline.h
// parallel_grids, beside a decode, a hash and a store that run on one) for 20-70 ms; beyond one
// per core, more in flight only adds latency and memory to every call (16 clients on 2 cores:
// p50 3.0 s, RSS 1.3 GiB before this).
// A waiting call gives up when its deadline passes or the client cancels: nothing is stored.
//
// How long an admitted call may wait is bounded by a target measured on the service itself:
// `max_wait_service_times` x the recent mean service time. A call that would wait longer (the
// calls ahead of it, spread over the slots, times that mean) is refused at once, and one that has
// waited that long in the queue leaves it refused: under overload an admitted call's latency
// stays near one service time plus the target, and the rest learn at once when to come back.
// A freed slot is handed to the call that waited longest (first come, first served), so no
// slot stays free while a call waits.
//
// The retry hint is the time the queue ahead of a refused call should take to drain, from the
// mean service time of the recent calls; it is sent as trailing metadata `retry-after-ms` and in
// the message.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <string>

namespace rivet::server {

struct AdmissionOptions {
  // Calls analysed at once; 0 = one per hardware core. A frame's two grids run on two threads,
  // but its decode, hash and store on one: one per two cores left a core idle during those, and
  // 2 cores took 19.6 PNG rivets/s with one slot against 29.2 with two, the overloaded p99 at
  // 1.44 x the one-client p99 (load_bench, docs/service.md, "Admission control and health").
  int max_in_flight = 0;
  // Calls waiting for a slot beyond those; -1 = twice max_in_flight.
  int max_queued = -1;
  // Longest a call waits in the queue before it is refused (its deadline may end it earlier), ms:
  // the hard bound, whatever the service times.
  int max_queue_wait_ms = 10000;
  // Longest an admitted call may wait for a slot, in recent mean service times (see above): two,
  // so that a call admitted under overload takes at most about three service times, against one
  // unloaded. 0 = no such bound (only max_queue_wait_ms and max_queued).
  double max_wait_service_times = 2.0;

  // Empty when usable, otherwise what is wrong.
  std::string Check() const;
  // The options with 0 / -1 resolved to their numbers.
  AdmissionOptions Resolved() const;
};

class AdmissionController {
 public:
  explicit AdmissionController(const AdmissionOptions& options);

  // Held while a call is admitted; releasing it admits the next waiting call.
  class Ticket {
   public:
    Ticket(Ticket&& other) noexcept;
    Ticket(const Ticket&) = delete;
    Ticket& operator=(const Ticket&) = delete;
    Ticket& operator=(Ticket&&) = delete;
    ~Ticket();

   private:
    friend class AdmissionController;
    explicit Ticket(AdmissionController* controller);
    AdmissionController* controller_;
    std::chrono::steady_clock::time_point admitted_at_;
  };

  // Admits the call now or after a wait in the queue. Throws StatusError: RESOURCE_EXHAUSTED
  // (queue full, or waited max_queue_wait_ms; with `retry-after-ms` trailing metadata on
  // `context`), DEADLINE_EXCEEDED or CANCELLED (the caller gave up while waiting). `context`
  // may be null (no deadline).
  Ticket Admit(grpc::ServerContext* context, const char* rpc);
  // Throws what Admit would throw at once if it were called now (the queue full, or a wait past
  // the target expected), and admits nothing. For the start of a call whose checks before Admit
  // cost time (Measure hashes its frame to look up a replay): under overload the refusal then
  // costs no more than it must, and the CPU goes to the admitted calls.
  void RefuseIfFull(grpc::ServerContext* context, const char* rpc) const;

  int in_flight() const;
  int queued() const;
  const AdmissionOptions& options() const { return options_; }

 private:
  // A call waiting for a slot; Release hands it one by setting `granted`.
  struct Waiter {
    std::condition_variable slot_given;
    bool granted = false;
  };

  void Release(std::chrono::steady_clock::duration service_time);
  Ticket Wait(grpc::ServerContext* context, const char* rpc, double wait_target_ms,
              std::unique_lock<std::mutex>& lock);
  // Throws the refusal when a call arriving now may not wait (RefuseIfFull); returns the target.
  double CheckRoomLocked(grpc::ServerContext* context, const char* rpc) const;
  [[noreturn]] void RefuseLocked(grpc::ServerContext* context, const char* rpc, const std::string& why) const;
  // The longest an admitted call may wait now, ms.
  double WaitTargetMsLocked() const;
  // How long a call queued now would wait for a slot, ms.
  double ExpectedWaitMsLocked() const;
  int RetryAfterMsLocked() const;
  std::string LoadLocked() const;

  const AdmissionOptions options_;
  mutable std::mutex mutex_;
  int in_flight_ = 0;
  std::deque<Waiter*> waiting_;     // oldest first
  double mean_service_ms_ = 100.0;  // exponentially weighted, seeded with a typical measurement
};

}  // namespace rivet::server

#pragma once
// A small pool of sessions (a connection with its prepared statements), leased to one thread at
// a time: an idle session, a new one while fewer than the maximum exist, else a wait for one.
// Shared by the SQLite and the PostgreSQL repositories; a session found unfit when it comes back
// (left inside a transaction, or its connection lost) is closed rather than handed out again.
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <vector>

namespace rivet::storage {

template <typename S>
class LeasePool {
 public:
  // `open` makes a new session (it may throw: nothing is counted then); `reusable` says whether
  // a returned one may serve the next caller.
  LeasePool(int max_sessions, std::function<std::unique_ptr<S>()> open, std::function<bool(S&)> reusable)
      : max_sessions_(max_sessions), open_session_(std::move(open)), reusable_(std::move(reusable)) {}

  // Returns its session to the pool when it goes out of scope.
  class Lease {
   public:
    Lease(LeasePool& pool, std::unique_ptr<S> session) : pool_(pool), session_(std::move(session)) {}
    ~Lease() { pool_.Release(std::move(session_)); }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
    S& operator*() const { return *session_; }
    S* operator->() const { return session_.get(); }

   private:
    LeasePool& pool_;
    std::unique_ptr<S> session_;
  };

  Lease Acquire() {
    {
      std::unique_lock lock(mutex_);
      released_.wait(lock, [this] { return !idle_.empty() || open_ < max_sessions_; });
      if (!idle_.empty()) {
        std::unique_ptr<S> session = std::move(idle_.back());
        idle_.pop_back();
        return Lease(*this, std::move(session));
      }
      ++open_;
    }
    // Opening a connection and preparing its statements takes a while: not under the lock.
    try {
      return Lease(*this, open_session_());
    } catch (...) {
      const std::lock_guard lock(mutex_);
      --open_;
      released_.notify_one();
      throw;
    }
  }

 private:
  void Release(std::unique_ptr<S> session) {
    const bool reusable = reusable_(*session);
    if (!reusable) session.reset();
    const std::lock_guard lock(mutex_);
    if (reusable) {
      idle_.push_back(std::move(session));
    } else {
      --open_;
    }
    released_.notify_one();
  }

  const int max_sessions_;
  const std::function<std::unique_ptr<S>()> open_session_;
  const std::function<bool(S&)> reusable_;
  std::mutex mutex_;
  std::condition_variable released_;
  std::vector<std::unique_ptr<S>> idle_;
  int open_ = 0;
};

}  // namespace rivet::storage

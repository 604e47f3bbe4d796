#pragma once
// Bounds on the server-streaming calls (ExportMeasurements). They run on gRPC's callback API, so
// a client that opens a stream and never reads holds no thread, only the call's buffers; this
// bounds those: streams at once per caller and in all (past either, RESOURCE_EXHAUSTED at once
// with `retry-after-ms`), how long one record may wait for its client to read it, and how long a
// stream may last. A watchdog thread cancels a stream past either time, so that a stalled or
// forgotten reader gives its slot back.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>

namespace rivet::server {

struct StreamOptions {
  // Streams one caller (its identity: a certificate's, or anonymous@host) may hold at once: a
  // report or an export needs one; more from one caller is a loop that forgot to close them.
  int max_streams_per_caller = 4;
  // Streams in all: each holds a page of records and gRPC's buffers (with points, a few MiB).
  int max_streams_total = 32;
  // Longest a record may wait for its client to take it before the stream is cancelled, ms: a
  // reader that stopped reading, not a slow network (a page of records is well under a second).
  int max_write_wait_ms = 30000;
  // Longest one stream may last, ms: an export of a plant's whole history takes seconds.
  int max_stream_ms = 600000;
  // Records read from the database at once per stream.
  int page_records = 50;

  // Empty when usable, otherwise what is wrong.
  std::string Check() const;
};

class StreamGate {
 public:
  explicit StreamGate(const StreamOptions& options);
  ~StreamGate();
  StreamGate(const StreamGate&) = delete;
  StreamGate& operator=(const StreamGate&) = delete;

  // One open stream. The reactor reports its writes; Close() (from OnDone) gives the slot back
  // and leaves the context alone from then on.
  class Stream : public std::enable_shared_from_this<Stream> {
   public:
    void WriteStarted();
    void WriteDone();
    void Close();

   private:
    friend class StreamGate;
    Stream(StreamGate* gate, grpc::CallbackServerContext* context, std::string caller);
    // True when it was cancelled now: past max_stream_ms, or a write past max_write_wait_ms.
    bool CancelIfOverdue(std::chrono::steady_clock::time_point now);

    StreamGate* const gate_;
    std::recursive_mutex mutex_;            // TryCancel may run the reactor's OnDone (Close) on this thread
    grpc::CallbackServerContext* context_;  // null once closed
    const std::string caller_;
    const std::chrono::steady_clock::time_point opened_at_;
    std::chrono::steady_clock::time_point write_started_at_;
    bool writing_ = false;
    bool cancelled_ = false;
  };

  // A slot for a stream of `caller`, or StatusError RESOURCE_EXHAUSTED (with `retry-after-ms`
  // trailing metadata on `context`) when the caller or the server holds as many as allowed.
  std::shared_ptr<Stream> Open(grpc::CallbackServerContext* context, const std::string& caller,
                               const char* rpc);

  int open_streams() const;
  const StreamOptions& options() const { return options_; }

 private:
  void Closed(const std::shared_ptr<Stream>& stream);
  void Watch();
  int RetryAfterMsLocked() const;

  const StreamOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable stop_;
  bool stopping_ = false;
  std::set<std::shared_ptr<Stream>> streams_;
  std::map<std::string, int> per_caller_;
  double mean_stream_ms_ = 1000.0;  // exponentially weighted, for the retry hint
  std::thread watchdog_;
};

}  // namespace rivet::server

// Hostile readers against the built rivetd on loopback (issue 23, item 1): export streams that
// are never read, and calls that hold every thread of gRPC's synchronous server. What must hold:
// an operator's Measure is answered (OK, within a generous deadline: no wall-clock assertion),
// health says what is true (SERVING while the service serves, NOT_SERVING when it cannot, and
// SERVING again afterwards), and every refusal is rivetd's own RESOURCE_EXHAUSTED with a
// `retry-after-ms` hint, never gRPC's "Server Threadpool Exhausted".
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "grpc/health/v1/health.grpc.pb.h"
#include "rivet/v1/measurement_service.grpc.pb.h"
#include "tests/integration/server_process.h"
#include "tests/service_support.h"
#include "tests/sim_support.h"

namespace rivet::testing {
namespace {

using grpc::StatusCode;
using namespace std::chrono_literals;
constexpr const char* kDevice = "RH-STREAM";
constexpr const char* kPart = "P-STREAM";

std::chrono::system_clock::time_point In(std::chrono::seconds seconds) {
  return std::chrono::system_clock::now() + seconds;
}

// A channel on a TCP connection of its own. A stalling reader also announces a tiny HTTP/2
// window (1 KiB, no BDP probing): the server's first record fills it, so each stream stalls at
// once, as a client that stops reading does after a few MiB.
std::shared_ptr<grpc::Channel> Channel(const std::string& address, bool stalling = false) {
  grpc::ChannelArguments arguments;
  arguments.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  arguments.SetMaxSendMessageSize(64 << 20);
  if (stalling) {
    arguments.SetInt(GRPC_ARG_HTTP2_STREAM_LOOKAHEAD_BYTES, 1024);
    arguments.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  }
  return grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), arguments);
}

// Health as a container's probe asks it: a new connection each time, a deadline.
grpc::health::v1::HealthCheckResponse::ServingStatus Health(const std::string& address) {
  grpc::ClientContext context;
  context.set_deadline(In(30s));
  grpc::health::v1::HealthCheckResponse response;
  const grpc::Status status = grpc::health::v1::Health::NewStub(Channel(address))
                                  ->Check(&context, grpc::health::v1::HealthCheckRequest(), &response);
  EXPECT_TRUE(status.ok()) << "health did not answer: " << status.error_message();
  return response.status();
}

// Polls `condition` every 100 ms for up to `limit`; whether it came true.
bool Eventually(const std::function<bool()>& condition, std::chrono::seconds limit = 60s) {
  const auto give_up = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < give_up) {
    if (condition()) return true;
    std::this_thread::sleep_for(100ms);
  }
  return condition();
}

std::string TrailingValue(const grpc::ClientContext& context, const std::string& key) {
  const auto& trailers = context.GetServerTrailingMetadata();
  const auto found = trailers.find(key);
  return found == trailers.end() ? "" : std::string(found->second.data(), found->second.size());
}

// A rivetd with `args`, a calibrated device and two stored measurements with their points.
struct StoredServer {
  explicit StoredServer(std::vector<std::string> args) : server(std::move(args)) {
    CalibrateSimulatedDevice(server.address(), kDevice);
    const std::vector<std::uint8_t> nominal = RenderPresetPng("nominal");
    for (const char* rivet : {"R1", "R2"}) {
      measure = MeasureRequestFor({kDevice, "MSN-STREAM", kPart, rivet, ""}, nominal);
      v1::MeasureResponse response;
      grpc::ClientContext context;
      context.set_deadline(In(120s));
      const grpc::Status status =
          v1::MeasurementService::NewStub(Channel(server.address()))->Measure(&context, measure, &response);
      if (!status.ok()) throw std::runtime_error("setup Measure failed: " + status.error_message());
    }
    measure.mutable_context()->set_rivet_id("R-OPERATOR");
  }

  // An operator's Measure on its own connection, with a generous deadline.
  grpc::Status Measure(grpc::ClientContext* context) const {
    context->set_deadline(In(120s));
    v1::MeasureResponse response;
    return v1::MeasurementService::NewStub(Channel(server.address()))->Measure(context, measure, &response);
  }

  ServerProcess server;
  v1::MeasureRequest measure;
};

v1::ExportMeasurementsRequest ExportWithPoints() {
  v1::ExportMeasurementsRequest request;
  request.mutable_filter()->set_part_number(kPart);
  request.set_include_points(true);
  return request;
}

// Export streams opened and never read.
class UnreadStreams {
 public:
  UnreadStreams(const std::string& address, int count)
      : stub_(v1::MeasurementService::NewStub(Channel(address, true))) {
    for (int i = 0; i < count; ++i) Open();
  }
  ~UnreadStreams() { CancelAll(); }

  void Open() {
    auto context = std::make_unique<grpc::ClientContext>();
    context->set_deadline(In(600s));
    readers_.push_back(stub_->ExportMeasurements(context.get(), ExportWithPoints()));
    // Until the server's initial metadata arrives (with its first record, sent once the stream
    // holds its slot), the call may still be on its way: a call made next on another channel
    // could reach the server first and take the slot this one was meant to hold.
    readers_.back()->WaitForInitialMetadata();
    contexts_.push_back(std::move(context));
  }
  // Reads what each stream still delivers and returns its status.
  std::vector<grpc::Status> Drain() {
    std::vector<grpc::Status> statuses;
    v1::MeasurementRecord record;
    for (auto& reader : readers_) {
      while (reader->Read(&record)) {
      }
      statuses.push_back(reader->Finish());
    }
    readers_.clear();
    contexts_.clear();
    return statuses;
  }
  void CancelAll() {
    for (auto& context : contexts_) context->TryCancel();
    Drain();
  }

 private:
  std::unique_ptr<v1::MeasurementService::Stub> stub_;
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts_;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::MeasurementRecord>>> readers_;
};

// One export read to its end: its status, with its trailing metadata in `context`.
grpc::Status ReadExport(const std::string& address, grpc::ClientContext& context, int* records = nullptr) {
  context.set_deadline(In(60s));
  auto reader =
      v1::MeasurementService::NewStub(Channel(address))->ExportMeasurements(&context, ExportWithPoints());
  v1::MeasurementRecord record;
  int read = 0;
  while (reader->Read(&record)) ++read;
  if (records != nullptr) *records = read;
  return reader->Finish();
}

// The attack, with more streams: 50 unread exports (14 held every thread before). The
// server is told to allow all 50 to one caller, so that they are all held open at once; the
// 51st is refused, which shows that the server holds the 50.
TEST(StreamBoundsTest, FiftyUnreadExportsCannotStopAnOperatorsMeasureAndHealthStaysTrue) {
  // The write wait far beyond the test: on a loaded machine opening the 50 can take longer than
  // the default 30 s, and the first ones would be cancelled (as designed) before the 51st came.
  StoredServer stored(
      {"--max-streams-per-caller", "50", "--max-streams", "64", "--stream-write-wait-ms", "600000"});
  const std::string& address = stored.server.address();
  UnreadStreams unread(address, 50);

  grpc::ClientContext refused_context;
  const grpc::Status refused = ReadExport(address, refused_context);
  EXPECT_EQ(refused.error_code(), StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_NE(refused.error_message().find("holds 50 open streams"), std::string::npos)
      << refused.error_message();
  EXPECT_FALSE(TrailingValue(refused_context, "retry-after-ms").empty()) << "no retry hint";

  EXPECT_EQ(Health(address), grpc::health::v1::HealthCheckResponse::SERVING);
  grpc::ClientContext measure_context;
  const grpc::Status measured = stored.Measure(&measure_context);
  EXPECT_TRUE(measured.ok()) << measured.error_message();
  EXPECT_EQ(Health(address), grpc::health::v1::HealthCheckResponse::SERVING);

  // The stalled streams end when their client gives up, and exports serve again.
  unread.CancelAll();
  int records = 0;
  EXPECT_TRUE(Eventually([&] {
    grpc::ClientContext context;
    return ReadExport(address, context, &records).ok();
  })) << "no export was admitted after the unread streams were cancelled";
  EXPECT_EQ(records, 3);  // R1, R2 and the operator's
}

// With the default bounds: one caller gets 4 streams, the 5th is refused at once; a stream whose
// record waits unread past --stream-write-wait-ms is cancelled by the server, which frees its slot.
TEST(StreamBoundsTest, UnreadStreamsAreBoundedPerCallerAndCancelledAfterTheWriteWait) {
  StoredServer stored({"--stream-write-wait-ms", "1000"});
  const std::string& address = stored.server.address();
  UnreadStreams unread(address, 4);

  grpc::ClientContext refused_context;
  const grpc::Status refused = ReadExport(address, refused_context);
  EXPECT_EQ(refused.error_code(), StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
  EXPECT_NE(refused.error_message().find("holds 4 open streams"), std::string::npos)
      << refused.error_message();
  EXPECT_FALSE(TrailingValue(refused_context, "retry-after-ms").empty()) << "no retry hint";

  // Nothing is cancelled on the client's side: only the server's write wait can free the slots.
  EXPECT_TRUE(Eventually([&] {
    grpc::ClientContext context;
    return ReadExport(address, context).ok();
  })) << "the unread streams kept their slots";
  // The server cancelled the stream whose slot the probe took; the others, read now, may have
  // been cancelled too or may end as a read export does.
  int cancelled = 0;
  for (const grpc::Status& status : unread.Drain()) {
    cancelled += status.error_code() == StatusCode::CANCELLED;
    EXPECT_TRUE(status.ok() || status.error_code() == StatusCode::CANCELLED) << status.error_message();
  }
  EXPECT_GE(cancelled, 1);
}

// Calls that hold every thread of the synchronous server: server reflection's bidirectional
// stream holds one while its client sends nothing (gRPC's own service, open to every caller).
// With --threads 1 --queue 0 the server has 1 + 0 + 8 = 9 threads; 8 held streams leave none
// for another call, once --max-reflection-streams lets that many be served (the default, 2,
// does not: the last test). Health must then say NOT_SERVING, a Measure get rivetd's refusal
// with a retry hint, and both come back once the streams end.
class HeldReflectionStreams {
 public:
  HeldReflectionStreams(const std::string& address, int count) : channel_(Channel(address)), stub_(channel_) {
    for (int i = 0; i < count; ++i) {
      auto context = std::make_unique<grpc::ClientContext>();
      calls_.push_back(stub_.PrepareCall(
          context.get(), "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", &cq_));
      calls_.back()->StartCall(Tag(i));
      contexts_.push_back(std::move(context));
    }
    for (int i = 0; i < count; ++i) Next();  // every call started
  }
  ~HeldReflectionStreams() { End(); }

  // Reads on every stream and counts those the server ended (a read that fails), waiting up to
  // `limit` for `expected` of them.
  int EndedByServer(int expected, std::chrono::seconds limit) {
    responses_.resize(calls_.size());
    for (std::size_t i = 0; i < calls_.size(); ++i) calls_[i]->Read(&responses_[i], Tag(static_cast<int>(i)));
    int ended = 0;
    const auto give_up = std::chrono::system_clock::now() + limit;
    while (ended < expected) {
      void* tag = nullptr;
      bool ok = false;
      if (cq_.AsyncNext(&tag, &ok, give_up) != grpc::CompletionQueue::GOT_EVENT) break;
      ended += !ok;
    }
    return ended;
  }

  void End() {
    if (contexts_.empty()) return;
    for (auto& context : contexts_) context->TryCancel();
    std::vector<grpc::Status> statuses(calls_.size());
    for (std::size_t i = 0; i < calls_.size(); ++i) calls_[i]->Finish(&statuses[i], Tag(static_cast<int>(i)));
    for (std::size_t i = 0; i < calls_.size(); ++i) Next();
    calls_.clear();
    contexts_.clear();
    cq_.Shutdown();
    void* tag = nullptr;
    bool ok = false;
    while (cq_.Next(&tag, &ok)) {
    }
  }

 private:
  static void* Tag(int i) { return reinterpret_cast<void*>(static_cast<std::intptr_t>(i + 1)); }
  void Next() {
    void* tag = nullptr;
    bool ok = false;
    cq_.Next(&tag, &ok);
  }

  std::shared_ptr<grpc::Channel> channel_;
  grpc::GenericStub stub_;
  grpc::CompletionQueue cq_;
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts_;
  std::vector<std::unique_ptr<grpc::GenericClientAsyncReaderWriter>> calls_;
  std::vector<grpc::ByteBuffer> responses_;
};

TEST(StreamBoundsTest, NoThreadLeftTurnsHealthNotServingAndRefusalsAreOurs) {
  StoredServer stored({"--threads", "1", "--queue", "0", "--max-reflection-streams", "16"});
  const std::string& address = stored.server.address();
  EXPECT_EQ(Health(address), grpc::health::v1::HealthCheckResponse::SERVING);
  {
    HeldReflectionStreams held(address, 8);
    EXPECT_TRUE(Eventually([&] {
      return Health(address) == grpc::health::v1::HealthCheckResponse::NOT_SERVING;
    })) << "health stayed SERVING with every call thread held";
    grpc::ClientContext context;
    const grpc::Status refused = stored.Measure(&context);
    EXPECT_EQ(refused.error_code(), StatusCode::RESOURCE_EXHAUSTED) << refused.error_message();
    EXPECT_EQ(refused.error_message().find("Threadpool"), std::string::npos) << refused.error_message();
    EXPECT_NE(refused.error_message().find("call threads is busy"), std::string::npos)
        << refused.error_message();
    EXPECT_FALSE(TrailingValue(context, "retry-after-ms").empty()) << "no retry hint";
  }
  EXPECT_TRUE(Eventually([&] { return Health(address) == grpc::health::v1::HealthCheckResponse::SERVING; }))
      << "health did not come back once the threads were free";
  grpc::ClientContext context;
  const grpc::Status measured = stored.Measure(&context);
  EXPECT_TRUE(measured.ok()) << measured.error_message();
}

// The same 8 held streams with the default bound: the server cancels each past the second at its
// start, so the threads stay free, health SERVING, and the operator's Measure is answered.
TEST(StreamBoundsTest, HeldReflectionStreamsPastTheBoundAreCancelledAndMeasureIsServed) {
  StoredServer stored({"--threads", "1", "--queue", "0"});
  const std::string& address = stored.server.address();
  HeldReflectionStreams held(address, 8);
  EXPECT_EQ(held.EndedByServer(6, 60s), 6) << "the server did not end the 6 streams past its bound of 2";
  EXPECT_EQ(Health(address), grpc::health::v1::HealthCheckResponse::SERVING);
  grpc::ClientContext context;
  const grpc::Status measured = stored.Measure(&context);
  EXPECT_TRUE(measured.ok()) << measured.error_message();
  EXPECT_EQ(Health(address), grpc::health::v1::HealthCheckResponse::SERVING);
}

}  // namespace
}  // namespace rivet::testing

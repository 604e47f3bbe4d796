#include "server/admission.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "server/status.h"

namespace rivet::server {
namespace {

using namespace std::chrono_literals;

AdmissionOptions Options(int in_flight, int queued, int wait_ms = 10000, double wait_service_times = 0) {
  AdmissionOptions options;
  options.max_in_flight = in_flight;
  options.max_queued = queued;
  options.max_queue_wait_ms = wait_ms;
  options.max_wait_service_times = wait_service_times;
  return options;
}

// Holds a slot for `ms`, so that the mean service time learns that figure.
void ServeFor(AdmissionController& admission, std::chrono::milliseconds ms) {
  const AdmissionController::Ticket ticket = admission.Admit(nullptr, "Measure");
  std::this_thread::sleep_for(ms);
}

grpc::StatusCode RefusalCode(AdmissionController& admission) {
  try {
    const AdmissionController::Ticket ticket = admission.Admit(nullptr, "Measure");
    return grpc::StatusCode::OK;
  } catch (const StatusError& error) {
    return error.code();
  }
}

TEST(AdmissionOptions, DefaultsResolveToOnePerCoreAndTwiceThatWaiting) {
  const AdmissionOptions resolved = AdmissionOptions{}.Resolved();
  EXPECT_EQ(resolved.max_in_flight, std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
  EXPECT_EQ(resolved.max_queued, 2 * resolved.max_in_flight);
  EXPECT_EQ(AdmissionOptions{}.Check(), "");
  EXPECT_NE(Options(-1, 0).Check().find("--threads"), std::string::npos);
  EXPECT_NE(Options(1, -2).Check().find("--queue"), std::string::npos);
  EXPECT_NE(Options(1, 0, -5).Check().find("--queue-wait-ms"), std::string::npos);
  EXPECT_NE(Options(1, 0, 10, -1).Check().find("--max-wait-service-times"), std::string::npos);
  EXPECT_GT(AdmissionOptions{}.max_wait_service_times, 0) << "the wait target is on by default";
}

TEST(AdmissionController, AdmitsUpToTheBoundThenQueuesThenRefuses) {
  AdmissionController admission(Options(1, 1));
  std::optional<AdmissionController::Ticket> first(admission.Admit(nullptr, "Measure"));
  EXPECT_EQ(admission.in_flight(), 1);

  std::atomic<bool> second_admitted = false;
  std::thread second([&] {
    const AdmissionController::Ticket ticket = admission.Admit(nullptr, "Measure");
    second_admitted = true;
  });
  while (admission.queued() == 0) std::this_thread::sleep_for(1ms);
  EXPECT_FALSE(second_admitted);

  // One in flight, one waiting: a third call is refused at once, with a retry hint.
  try {
    const AdmissionController::Ticket third = admission.Admit(nullptr, "Measure");
    ADD_FAILURE() << "a call past the queue was admitted";
  } catch (const StatusError& error) {
    EXPECT_EQ(error.code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    const std::string message = error.what();
    EXPECT_NE(message.find("1 of 1 slots busy, 1 waiting"), std::string::npos) << message;
    EXPECT_NE(message.find("retry after about"), std::string::npos) << message;
    EXPECT_NE(message.find("nothing was stored"), std::string::npos) << message;
  }

  first.reset();  // the slot freed goes to the waiting call
  second.join();
  EXPECT_TRUE(second_admitted);
  EXPECT_EQ(admission.in_flight(), 0);
  EXPECT_EQ(admission.queued(), 0);
  EXPECT_EQ(RefusalCode(admission), grpc::StatusCode::OK);
}

TEST(AdmissionController, AWaitLongerThanTheBoundIsRefused) {
  // The first waiting call expects half the 100 ms seed of the mean service time: under the
  // 300 ms bound, so it waits, and is refused when the bound passes.
  AdmissionController admission(Options(1, 4, 300));
  const AdmissionController::Ticket held = admission.Admit(nullptr, "Measure");
  const auto start = std::chrono::steady_clock::now();
  EXPECT_EQ(RefusalCode(admission), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_GE(std::chrono::steady_clock::now() - start, 300ms);
  EXPECT_EQ(admission.queued(), 0) << "a refused call left the queue";
}

TEST(AdmissionController, ACallExpectedToWaitPastTheHardBoundIsRefusedAtOnce) {
  // Expected wait 50 ms (half the seed mean), bound 30 ms: refused without queueing.
  AdmissionController admission(Options(1, 4, 30));
  const AdmissionController::Ticket held = admission.Admit(nullptr, "Measure");
  try {
    const AdmissionController::Ticket ticket = admission.Admit(nullptr, "Measure");
    ADD_FAILURE() << "admitted";
  } catch (const StatusError& error) {
    EXPECT_EQ(error.code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_NE(std::string(error.what()).find("would wait about 50 ms"), std::string::npos) << error.what();
  }
  EXPECT_EQ(admission.queued(), 0);
}

TEST(AdmissionController, ACallThatWouldWaitPastTheTargetIsRefusedAtOnce) {
  // Target: 2 service times. With one slot busy, the first waiting call expects half a service
  // time, the second 1.5, the third 2.5: refused at once, whatever --queue allows.
  AdmissionController admission(Options(1, 16, 600000, 2.0));
  for (int i = 0; i < 3; ++i) ServeFor(admission, 100ms);  // the mean stays near its 100 ms seed
  const AdmissionController::Ticket held = admission.Admit(nullptr, "Measure");
  std::vector<std::thread> waiting;
  for (int i = 0; i < 2; ++i) {
    while (admission.queued() != i) std::this_thread::sleep_for(1ms);
    waiting.emplace_back([&] {
      try {
        const AdmissionController::Ticket ticket = admission.Admit(nullptr, "Measure");
      } catch (const StatusError&) {  // waited past the target: also a refusal, checked below
      }
    });
  }
  while (admission.queued() < 2) std::this_thread::sleep_for(1ms);
  try {
    const AdmissionController::Ticket third = admission.Admit(nullptr, "Measure");
    ADD_FAILURE() << "a call expected to wait past the target was admitted";
  } catch (const StatusError& error) {
    EXPECT_EQ(error.code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    const std::string message = error.what();
    EXPECT_NE(message.find("an admitted call may wait"), std::string::npos) << message;
    EXPECT_NE(message.find("1 of 1 slots busy, 2 waiting"), std::string::npos) << message;
    EXPECT_NE(message.find("retry after about"), std::string::npos) << message;
  }
  for (std::thread& t : waiting) t.join();  // each admitted or refused once the target passes
  EXPECT_EQ(admission.queued(), 0);
}

TEST(AdmissionController, AFreedSlotGoesToTheOldestWaitingCallNeverStaysFree) {
  AdmissionController admission(Options(1, 4));
  std::optional<AdmissionController::Ticket> first(admission.Admit(nullptr, "Measure"));
  std::vector<int> order;
  std::mutex order_mutex;
  std::vector<std::thread> waiting;
  for (int i = 0; i < 3; ++i) {
    while (admission.queued() != i) std::this_thread::sleep_for(1ms);
    waiting.emplace_back([&, i] {
      const AdmissionController::Ticket ticket = admission.Admit(nullptr, "Measure");
      const std::lock_guard lock(order_mutex);
      order.push_back(i);
      // While this call holds the slot, the slot is counted busy: never "0 busy, N waiting".
      EXPECT_EQ(admission.in_flight(), 1);
    });
  }
  while (admission.queued() != 3) std::this_thread::sleep_for(1ms);
  first.reset();
  for (std::thread& t : waiting) t.join();
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(admission.in_flight(), 0);
}

TEST(AdmissionController, RefuseIfFullRefusesWhatAdmitWouldAndAdmitsNothing) {
  AdmissionController admission(Options(1, 0));
  admission.RefuseIfFull(nullptr, "Measure");  // a free slot: no refusal
  EXPECT_EQ(admission.in_flight(), 0) << "RefuseIfFull admitted a call";
  const AdmissionController::Ticket held = admission.Admit(nullptr, "Measure");
  EXPECT_THROW(admission.RefuseIfFull(nullptr, "Measure"), StatusError);
  EXPECT_EQ(admission.in_flight(), 1);
}

TEST(AdmissionController, NoQueueRefusesEverythingPastTheSlots) {
  AdmissionController admission(Options(2, 0));
  const AdmissionController::Ticket a = admission.Admit(nullptr, "Measure");
  const AdmissionController::Ticket b = admission.Admit(nullptr, "Capture");
  EXPECT_EQ(RefusalCode(admission), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(admission.in_flight(), 2);
}

}  // namespace
}  // namespace rivet::server

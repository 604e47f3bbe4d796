"""The retry policy, with a fake clock and fake gRPC errors: no network."""

import random
import unittest

import grpc

from mes_retry import CallOutcome, RetryPolicy, call_with_retry, is_retryable


class FakeRpcError(grpc.RpcError):
    def __init__(self, code, details="fake"):
        super().__init__(details)
        self._code = code
        self._details = details

    def code(self):
        return self._code

    def details(self):
        return self._details


class ScriptedCall:
    """Raises the scripted errors in turn, then answers."""

    def __init__(self, *errors, answer="ok"):
        self.errors = list(errors)
        self.answer = answer
        self.calls = 0

    def __call__(self):
        self.calls += 1
        if self.errors:
            raise FakeRpcError(self.errors.pop(0))
        return self.answer


UNAVAILABLE = grpc.StatusCode.UNAVAILABLE
DEADLINE = grpc.StatusCode.DEADLINE_EXCEEDED


class RetryTest(unittest.TestCase):
    def setUp(self):
        self.sleeps = []
        self.policy = RetryPolicy(max_attempts=4, initial_delay_s=0.5, max_delay_s=8.0)

    def run_call(self, call, idempotent=True, policy=None):
        outcome = CallOutcome()
        answer = call_with_retry(call, policy or self.policy, idempotent, outcome=outcome,
                                 sleep=self.sleeps.append, rng=random.Random(1))
        return answer, outcome

    def test_first_answer_needs_no_wait(self):
        answer, outcome = self.run_call(ScriptedCall())
        self.assertEqual((answer, outcome.attempts, self.sleeps), ("ok", 1, []))

    def test_unavailable_is_retried_until_an_answer(self):
        call = ScriptedCall(UNAVAILABLE, UNAVAILABLE)
        answer, outcome = self.run_call(call, idempotent=False)
        self.assertEqual((answer, call.calls, outcome.attempts), ("ok", 3, 3))
        self.assertEqual(len(self.sleeps), 2)
        self.assertEqual(self.sleeps, outcome.waits_s)

    def test_attempts_are_capped_and_the_last_error_raised(self):
        call = ScriptedCall(UNAVAILABLE, UNAVAILABLE, UNAVAILABLE, DEADLINE, UNAVAILABLE)
        with self.assertRaises(grpc.RpcError) as raised:
            self.run_call(call)
        self.assertEqual(call.calls, 4)  # max_attempts, the first call included
        self.assertEqual(raised.exception.code(), DEADLINE)
        self.assertEqual(len(self.sleeps), 3)  # no wait after the last attempt

    def test_deadline_is_retried_only_with_an_idempotency_key(self):
        answer, _ = self.run_call(ScriptedCall(DEADLINE), idempotent=True)
        self.assertEqual(answer, "ok")
        call = ScriptedCall(DEADLINE)
        with self.assertRaises(grpc.RpcError):
            self.run_call(call, idempotent=False)
        self.assertEqual(call.calls, 1)

    def test_other_errors_are_not_retried(self):
        for code in (grpc.StatusCode.INVALID_ARGUMENT, grpc.StatusCode.FAILED_PRECONDITION,
                     grpc.StatusCode.ALREADY_EXISTS, grpc.StatusCode.INTERNAL, grpc.StatusCode.NOT_FOUND):
            call = ScriptedCall(code)
            with self.assertRaises(grpc.RpcError) as raised:
                self.run_call(call)
            self.assertEqual((call.calls, raised.exception.code()), (1, code))
        self.assertEqual(self.sleeps, [])

    def test_one_attempt_means_no_retry(self):
        call = ScriptedCall(UNAVAILABLE)
        with self.assertRaises(grpc.RpcError):
            self.run_call(call, policy=RetryPolicy(max_attempts=1))
        self.assertEqual(call.calls, 1)

    def test_on_retry_is_told_each_wait(self):
        seen = []
        call_with_retry(ScriptedCall(UNAVAILABLE, UNAVAILABLE), self.policy, True, sleep=lambda s: None,
                        rng=random.Random(2), on_retry=lambda n, e, w: seen.append((n, e.code(), w)))
        self.assertEqual([(n, c) for n, c, _ in seen], [(1, UNAVAILABLE), (2, UNAVAILABLE)])


class BackoffTest(unittest.TestCase):
    def test_waits_double_up_to_the_cap_within_the_jitter_band(self):
        policy = RetryPolicy(max_attempts=10, initial_delay_s=0.5, max_delay_s=4.0)
        rng = random.Random(7)
        for retry, ceiling in [(1, 0.5), (2, 1.0), (3, 2.0), (4, 4.0), (5, 4.0), (9, 4.0)]:
            for _ in range(200):
                wait = policy.delay_s(retry, rng)
                self.assertGreaterEqual(wait, 0.5 * ceiling, retry)
                self.assertLess(wait, ceiling, retry)

    def test_jitter_spreads_clients_apart(self):
        policy = RetryPolicy()
        waits = {round(policy.delay_s(3, random.Random(seed)), 6) for seed in range(20)}
        self.assertGreater(len(waits), 15)

    def test_policy_check(self):
        self.assertIsNone(RetryPolicy().check())
        self.assertIn("--attempts 0", RetryPolicy(max_attempts=0).check())
        self.assertIn("--backoff-s", RetryPolicy(initial_delay_s=-1.0).check())
        self.assertIn("--backoff-s", RetryPolicy(initial_delay_s=float("nan")).check())


class RetryableTest(unittest.TestCase):
    def test_table(self):
        self.assertTrue(is_retryable(UNAVAILABLE, idempotent=False))
        self.assertTrue(is_retryable(DEADLINE, idempotent=True))
        self.assertFalse(is_retryable(DEADLINE, idempotent=False))
        self.assertFalse(is_retryable(grpc.StatusCode.RESOURCE_EXHAUSTED, idempotent=True))


if __name__ == "__main__":
    unittest.main()

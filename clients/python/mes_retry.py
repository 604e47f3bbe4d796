"""Retrying a gRPC call: which failures are worth another attempt, and how long to wait.

UNAVAILABLE means the call did not reach a serving rivetd (connection refused or dropped, the
server restarting) or, for Capture, that the camera gave no frame yet: both pass. It is retried.
DEADLINE_EXCEEDED is ambiguous: the server may have measured and stored the rivet and only the
answer was late. It is retried only when the request carries an idempotency key, because then
the server answers the retry with the stored result (replayed) instead of storing it twice.
Anything else (INVALID_ARGUMENT, FAILED_PRECONDITION, ...) would fail the same way again.

The wait before retry n (n = 1, 2, ...) is min(max_delay_s, initial_delay_s * 2^(n-1)) times a
random factor in [0.5, 1): exponential so that a restarting server is not hammered, with jitter
so that several stations that lost the server together do not come back in lock-step.
"""

import random
import time
from dataclasses import dataclass
from typing import Callable, List, Optional, TypeVar

import grpc

T = TypeVar("T")


@dataclass(frozen=True)
class RetryPolicy:
    max_attempts: int = 6  # calls in all, the first one included
    initial_delay_s: float = 0.5
    max_delay_s: float = 8.0

    def check(self) -> Optional[str]:
        if self.max_attempts < 1:
            return f"--attempts {self.max_attempts} must be at least 1"
        if not self.initial_delay_s >= 0.0:
            return f"--backoff-s {self.initial_delay_s} must be a number of seconds >= 0"
        if self.max_delay_s < self.initial_delay_s:
            return "the longest wait must not be shorter than the first"
        return None

    def delay_s(self, retry: int, rng: random.Random) -> float:
        """The wait before retry number `retry` (1 = the second attempt)."""
        ceiling = min(self.max_delay_s, self.initial_delay_s * (2.0 ** (retry - 1)))
        return ceiling * (0.5 + 0.5 * rng.random())


def is_retryable(code: grpc.StatusCode, idempotent: bool) -> bool:
    if code == grpc.StatusCode.UNAVAILABLE:
        return True
    return code == grpc.StatusCode.DEADLINE_EXCEEDED and idempotent


@dataclass
class CallOutcome:
    attempts: int = 0
    waits_s: List[float] = None  # the waits before each retry, for the report and the tests

    def __post_init__(self):
        if self.waits_s is None:
            self.waits_s = []


def call_with_retry(
    call: Callable[[], T],
    policy: RetryPolicy,
    idempotent: bool,
    outcome: Optional[CallOutcome] = None,
    sleep: Callable[[float], None] = time.sleep,
    rng: Optional[random.Random] = None,
    on_retry: Optional[Callable[[int, grpc.RpcError, float], None]] = None,
) -> T:
    """Returns call()'s answer, retrying retryable failures up to policy.max_attempts calls.

    Raises the last grpc.RpcError when the attempts are used up or the failure is not
    retryable. `outcome` receives the number of attempts and the waits; `on_retry(retry,
    error, wait_s)` is told before each wait (for a log line).
    """
    rng = rng or random.Random()
    outcome = outcome if outcome is not None else CallOutcome()
    attempt = 0
    while True:
        attempt += 1
        outcome.attempts = attempt
        try:
            return call()
        except grpc.RpcError as error:
            code = error.code() if hasattr(error, "code") else grpc.StatusCode.UNKNOWN
            if not is_retryable(code, idempotent) or attempt >= policy.max_attempts:
                raise
            wait_s = policy.delay_s(attempt, rng)
            outcome.waits_s.append(wait_s)
            if on_retry is not None:
                on_retry(attempt, error, wait_s)
            sleep(wait_s)

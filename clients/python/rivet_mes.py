#!/usr/bin/env python3
"""rivet_mes: the MES example client of rivetd, and a test client of it.

Reads a work order (CSV: serial, part, rivet [, image, x_mm, y_mm, scene]; see mes_work_order.py),
measures each rivet through rivetd - Capture (the server's camera takes the frame) or Measure
(this client sends the frame) - and prints one line per rivet. Each rivet's request carries
the idempotency key ORDER/SERIAL/PART/RIVET, so re-running an order (after a crash, a timeout,
a lost answer) stores nothing twice: the server answers with the stored result, "(replayed)".

Exit codes, those of rivetctl (clients/cli/exit_codes.h); but where `rivetctl measure` exits 0
on a FAIL (one result), an order is judged as a whole, as the MES needs to know:
  0  every rivet PASS
  1  at least one rivet FAIL or INCONCLUSIVE: INCONCLUSIVE counts as not passed, because the
     rivet was not shown to be in tolerance and must be measured again or inspected by hand
  2  bad input: flags, the work order, a frame (nothing is sent when the order or flags are bad;
     a frame the server refuses, INVALID_ARGUMENT, is reported on its rivet's line)
  3  the server could not be reached, or kept timing out, after the retries: the rivets not
     yet sent are listed as NOT SENT; re-run the same order with the same --order-id
  4  the server refused or failed a call (e.g. FAILED_PRECONDITION: no calibration)
  5  refused by policy: the certificate's role does not allow the call (PERMISSION_DENIED), the
     server does not accept its identity (UNAUTHENTICATED), or the TLS handshake refused the
     client certificate (none given where one is required, another CA, expired); retrying
     will not help
When several apply, the first of 3, 5, 4, 2, 1 in that order is the exit code. Ctrl-C: 130.
Before anything is sent, one probe connection (mes_transport.py) checks that the TLS flags fit
the server: plaintext to a TLS port, TLS to a plaintext one or a --tls-ca that did not sign the
server's certificate exit 2, a client certificate the server requires or refuses exits 5, each
with what to pass instead; an unreachable server is left to the retries.

The generated stubs (rivet/v1/*_pb2*.py) are built by CMake into build/<preset>/python/, next
to a copy of this file: run build/release/python/rivet_mes.py, or put that folder on PYTHONPATH.
"""

import argparse
import json
import os
import random
import sys
from dataclasses import dataclass
from typing import List, Optional, TextIO

try:
    import grpc

    from rivet.v1 import measurement_pb2, measurement_service_pb2, measurement_service_pb2_grpc
except ImportError as import_error:  # pragma: no cover - depends on the installation
    sys.stderr.write(
        f"rivet_mes: {import_error}. It needs python3-grpcio and python3-protobuf (docker/packages.txt) "
        "and the stubs the build generates: run build/release/python/rivet_mes.py, or set "
        "PYTHONPATH=build/release/python\n"
    )
    sys.exit(2)

import mes_transport
from mes_retry import CallOutcome, RetryPolicy, call_with_retry
from mes_work_order import Rivet, WorkOrderError, read_work_order

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_UNAVAILABLE = 3
EXIT_SERVER_ERROR = 4
EXIT_REFUSED = 5
EXIT_INTERRUPTED = 130  # Ctrl-C, as a shell reports SIGINT
# Which exit code wins when rivets end differently: the one that most needs someone to act.
EXIT_PRECEDENCE = (EXIT_UNAVAILABLE, EXIT_REFUSED, EXIT_SERVER_ERROR, EXIT_BAD_INPUT, EXIT_FAILED)
# The exit code of each TLS problem the probe can tell (mes_transport.py).
TRANSPORT_EXIT_CODES = {
    mes_transport.SERVER_SPEAKS_TLS: EXIT_BAD_INPUT,
    mes_transport.SERVER_SPEAKS_PLAINTEXT: EXIT_BAD_INPUT,
    mes_transport.SERVER_NOT_TRUSTED: EXIT_BAD_INPUT,
    mes_transport.CLIENT_CERTIFICATE_NEEDED: EXIT_REFUSED,
    mes_transport.CLIENT_CERTIFICATE_REFUSED: EXIT_REFUSED,
}

# A raw Bayer PNG is ~25 MiB; gRPC's default limit is 4 MiB (rivetctl allows the same 256 MiB).
MAX_MESSAGE_BYTES = 256 * 1024 * 1024
# The channel's own reconnect backoff starts at 1 s and grows by 1.6; while it waits, every
# call fails at once with UNAVAILABLE. Starting it at 0.2 s keeps it below this client's waits
# (RetryPolicy), so a retry finds a server that has come back.
CHANNEL_OPTIONS = [
    ("grpc.max_send_message_length", MAX_MESSAGE_BYTES),
    ("grpc.max_receive_message_length", MAX_MESSAGE_BYTES),
    ("grpc.initial_reconnect_backoff_ms", 200),
    ("grpc.min_reconnect_backoff_ms", 200),
    ("grpc.max_reconnect_backoff_ms", 4000),
]

Verdict = measurement_pb2.MeasurementResult.Verdict
UNREACHABLE_CODES = (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.DEADLINE_EXCEEDED)


@dataclass
class RivetOutcome:
    rivet: Rivet
    response: Optional[object] = None  # MeasureResponse when the call succeeded
    error_code: Optional[grpc.StatusCode] = None
    error_message: str = ""
    attempts: int = 0
    sent: bool = True  # False: not sent, the order stopped before it

    @property
    def verdict(self) -> str:
        if not self.sent:
            return "NOT SENT"
        if self.response is None:
            return "ERROR"
        return Verdict.Name(self.response.record.result.verdict)

    @property
    def exit_code(self) -> int:
        if not self.sent:
            return EXIT_UNAVAILABLE
        if self.response is None:
            return exit_code_for_status(self.error_code)
        verdict = self.response.record.result.verdict
        if verdict == Verdict.PASS:
            return EXIT_OK
        if verdict in (Verdict.FAIL, Verdict.INCONCLUSIVE):
            return EXIT_FAILED
        return EXIT_SERVER_ERROR  # no verdict at all: the server broke the API's promise


def exit_code_for_status(code: Optional[grpc.StatusCode]) -> int:
    """As rivetctl's ReportStatus: unreachable 3, the request's fault 2, the server's 4."""
    if code in UNREACHABLE_CODES:
        return EXIT_UNAVAILABLE
    if code == grpc.StatusCode.INVALID_ARGUMENT:
        return EXIT_BAD_INPUT
    if code in (grpc.StatusCode.PERMISSION_DENIED, grpc.StatusCode.UNAUTHENTICATED):
        return EXIT_REFUSED
    return EXIT_SERVER_ERROR


def order_exit_code(outcomes: List[RivetOutcome]) -> int:
    codes = {outcome.exit_code for outcome in outcomes}
    for code in EXIT_PRECEDENCE:
        if code in codes:
            return code
    return EXIT_OK


def parse_args(argv: List[str]) -> argparse.Namespace:
    env = os.environ.get
    parser = argparse.ArgumentParser(
        prog="rivet_mes",
        description="Measure the rivets of a work order through rivetd, one line per rivet.",
        epilog="Exit codes: 0 every rivet PASS; 1 a rivet FAIL or INCONCLUSIVE; 2 bad flags, work order "
        "or frame; 3 server unreachable or timing out after the retries; 4 server refused or failed a call.",
    )
    parser.add_argument("work_order", help="CSV file: header serial,part,rivet [,image,x_mm,y_mm,scene]")
    parser.add_argument("--order-id", required=True,
                        help="work-order id; the idempotency key of each rivet is ORDER/SERIAL/PART/RIVET, "
                        "so re-running the same order stores nothing twice (a re-measurement needs a new id)")
    parser.add_argument("--mode", choices=("capture", "measure"), default="capture",
                        help="capture: the server's camera takes each frame; measure: send the frames "
                        "named by the image column or --image-dir (default: %(default)s)")
    parser.add_argument("--image-dir", help="measure mode: folder of the frames; relative image cells are "
                        "taken from it, and without an image column each rivet's frame is DIR/RIVET.png")
    parser.add_argument("--device", required=True, help="serial of the measuring head, e.g. RH-0001")
    parser.add_argument("--program", default="", help="aircraft programme, e.g. A350")
    parser.add_argument("--station", default="", help="work station, for traceability")
    parser.add_argument("--operator", default="", help="operator or robot program, for traceability")
    parser.add_argument("--tolerance-um", type=float, help="tolerance on |height| of any head point, um "
                        "(default: the server's)")
    parser.add_argument("--simulated", action="store_true",
                        help="measure mode: the frames come from the simulator (recorded with each result)")
    parser.add_argument("--json", action="store_true", help="one JSON object per rivet instead of the table")
    parser.add_argument("--address", default=env("RIVET_ADDRESS", "127.0.0.1:50051"),
                        help="rivetd host:port (env RIVET_ADDRESS; default: %(default)s)")
    parser.add_argument("--tls", action="store_true",
                        default=env("RIVET_TLS", "").lower() in ("1", "true", "yes", "on"),
                        help="use TLS with the system CA store (env RIVET_TLS)")
    parser.add_argument("--tls-ca", default=env("RIVET_TLS_CA"), help="CA bundle (PEM) to verify the server "
                        "with; implies TLS (env RIVET_TLS_CA)")
    parser.add_argument("--tls-cert", default=env("RIVET_TLS_CERT"),
                        help="client certificate chain (PEM) for mutual TLS (env RIVET_TLS_CERT)")
    parser.add_argument("--tls-key", default=env("RIVET_TLS_KEY"),
                        help="client private key (PEM) for mutual TLS (env RIVET_TLS_KEY)")
    parser.add_argument("--timeout", type=float, default=float(env("RIVET_TIMEOUT", "30")),
                        help="deadline of each call in seconds (env RIVET_TIMEOUT; default: %(default)s)")
    parser.add_argument("--attempts", type=int, default=RetryPolicy.max_attempts,
                        help="calls per rivet at most, retries of UNAVAILABLE and DEADLINE_EXCEEDED "
                        "included (default: %(default)s)")
    parser.add_argument("--backoff-s", type=float, default=RetryPolicy.initial_delay_s,
                        help="wait before the first retry, s; it doubles per retry up to "
                        f"{RetryPolicy.max_delay_s:g} s, with jitter (default: %(default)s)")
    return parser.parse_args(argv)


def check_args(args: argparse.Namespace) -> Optional[str]:
    """The flags' problem in words, or None. argparse checks types; this checks meaning."""
    if not args.address or ":" not in args.address:
        return f"--address '{args.address}' must be host:port of a rivetd server"
    if not args.timeout > 0:
        return f"--timeout {args.timeout:g} must be a positive number of seconds"
    if args.tolerance_um is not None and not args.tolerance_um > 0:
        return f"--tolerance-um {args.tolerance_um:g} must be positive"
    if not args.device.strip():
        return "--device must name the measuring head, e.g. RH-0001"
    if bool(args.tls_cert) != bool(args.tls_key):
        return "--tls-cert and --tls-key must be given together"
    for flag, path in (("--tls-ca", args.tls_ca), ("--tls-cert", args.tls_cert), ("--tls-key", args.tls_key)):
        if path and not os.path.isfile(path):
            return f"{flag} '{path}' does not exist or is not a file"
    if args.image_dir and args.mode != "measure":
        return "--image-dir goes with --mode measure"
    if args.image_dir and not os.path.isdir(args.image_dir):
        return f"--image-dir '{args.image_dir}' is not a folder"
    if args.simulated and args.mode != "measure":
        return "--simulated goes with --mode measure (a simulated camera marks its own frames)"
    return policy_of(args).check()


def policy_of(args: argparse.Namespace) -> RetryPolicy:
    return RetryPolicy(max_attempts=args.attempts, initial_delay_s=args.backoff_s,
                       max_delay_s=max(RetryPolicy.max_delay_s, args.backoff_s))


def uses_tls(args: argparse.Namespace) -> bool:
    return bool(args.tls or args.tls_ca or args.tls_cert)


def make_channel(args: argparse.Namespace) -> grpc.Channel:
    if not uses_tls(args):
        return grpc.insecure_channel(args.address, options=CHANNEL_OPTIONS)

    def read(path):
        with open(path, "rb") as f:
            return f.read()

    credentials = grpc.ssl_channel_credentials(
        root_certificates=read(args.tls_ca) if args.tls_ca else None,
        private_key=read(args.tls_key) if args.tls_key else None,
        certificate_chain=read(args.tls_cert) if args.tls_cert else None,
    )
    return grpc.secure_channel(args.address, credentials, options=CHANNEL_OPTIONS)


def build_context(rivet: Rivet, args: argparse.Namespace):
    context = measurement_service_pb2.MeasurementContext(
        aircraft_program=args.program,
        aircraft_serial=rivet.serial,
        part_number=rivet.part,
        rivet_id=rivet.rivet,
        device_id=args.device,
        station=args.station,
        operator_id=args.operator,
        request_id=rivet.request_id,
    )
    if rivet.x_mm is not None:
        context.part_x_mm = rivet.x_mm
        context.part_y_mm = rivet.y_mm
    return context


def build_request(rivet: Rivet, args: argparse.Namespace, image: Optional[bytes] = None):
    """The MeasureRequest (measure mode, with the frame's bytes) or CaptureRequest of a rivet."""
    options = measurement_service_pb2.MeasureOptions()
    if args.tolerance_um is not None:
        options.tolerance_um = args.tolerance_um
    context = build_context(rivet, args)
    if args.mode == "measure":
        return measurement_service_pb2.MeasureRequest(context=context, image=image, options=options,
                                                      simulated=args.simulated)
    return measurement_service_pb2.CaptureRequest(context=context, options=options,
                                                  simulated_scene=rivet.scene)


def measure_rivet(stub, rivet: Rivet, args: argparse.Namespace, policy: RetryPolicy,
                  log: TextIO, rng: random.Random, sleep=None) -> RivetOutcome:
    """One rivet through Capture or Measure, with retries; never raises for a gRPC failure."""
    if args.mode == "measure":
        try:
            with open(rivet.image_path, "rb") as f:
                image = f.read()
        except OSError as error:
            return RivetOutcome(rivet, error_code=grpc.StatusCode.INVALID_ARGUMENT, sent=True,
                                error_message=f"cannot read frame '{rivet.image_path}': {error.strerror}")
        request = build_request(rivet, args, image)
        method = stub.Measure
    else:
        request = build_request(rivet, args)
        method = stub.Capture

    def on_retry(retry, error, wait_s):
        log.write(f"rivet_mes: line {rivet.line} rivet {rivet.rivet}: {error.code().name} "
                  f"({error.details()}); retry {retry} of {policy.max_attempts - 1} in {wait_s:.2f} s\n")
        log.flush()

    outcome = CallOutcome()
    kwargs = {"sleep": sleep} if sleep is not None else {}
    try:
        response = call_with_retry(lambda: method(request, timeout=args.timeout), policy,
                                   idempotent=bool(rivet.request_id), outcome=outcome, rng=rng,
                                   on_retry=on_retry, **kwargs)
    except grpc.RpcError as error:
        message = error.details() or ""
        if error.code() == grpc.StatusCode.ALREADY_EXISTS:
            # The key is stored for another frame: this order id was measured before with other
            # frames (Measure compares the frame). Re-measuring is a new order.
            message += " (re-measuring a rivet needs a new --order-id)"
        return RivetOutcome(rivet, error_code=error.code(), error_message=message, attempts=outcome.attempts)
    return RivetOutcome(rivet, response=response, attempts=outcome.attempts)


class TableWriter:
    """One aligned line per rivet, written as each rivet finishes (the id columns' widths are
    known from the whole order beforehand)."""

    def __init__(self, rivets: List[Rivet], out: TextIO):
        self.out = out
        self.widths = [
            max([len("SERIAL")] + [len(r.serial) for r in rivets]),
            max([len("PART")] + [len(r.part) for r in rivets]),
            max([len("RIVET")] + [len(r.rivet) for r in rivets]),
        ]

    def _ids(self, serial, part, rivet):
        return "  ".join(text.ljust(width) for text, width in zip((serial, part, rivet), self.widths))

    def header(self):
        self.out.write(f"{self._ids('SERIAL', 'PART', 'RIVET')}  {'VERDICT':<12}  {'MEAN um':>8}  "
                       f"{'MAX|h| um':>9}  {'U um':>6}  RESULT\n")

    def write(self, outcome: RivetOutcome):
        self.out.write(format_line(outcome, self._ids(outcome.rivet.serial, outcome.rivet.part,
                                                      outcome.rivet.rivet)) + "\n")
        self.out.flush()


def _has_head_points(result) -> bool:
    return result.rivet_point_count > 0


def _grids_name(result) -> str:
    """BOTH_GRIDS, RED_ONLY, ...: which grids the heights come from."""
    return measurement_pb2.MeasurementResult.GridUse.Name(result.grids)


def format_line(outcome: RivetOutcome, ids: str) -> str:
    """ids, verdict, mean height, max |h|, U (expanded, of the mean), result id, notes."""
    if outcome.response is None:
        if not outcome.sent:
            note = "not sent: the server is unreachable; re-run the same order with the same --order-id"
        else:
            tries = f" after {outcome.attempts} attempts" if outcome.attempts > 1 else ""
            code = outcome.error_code.name if outcome.error_code else "ERROR"
            note = f"{code}{tries}: {outcome.error_message}" if outcome.error_message else f"{code}{tries}"
        return f"{ids}  {outcome.verdict:<12}  {'-':>8}  {'-':>9}  {'-':>6}  {'-':<36}  {note}"
    record = outcome.response.record
    result = record.result
    if _has_head_points(result):
        numbers = (f"{result.mean_height_um:>+8.1f}  {result.max_abs_height_um:>9.1f}  "
                   f"{result.mean_uncertainty_um:>6.2f}")
    else:
        numbers = f"{'-':>8}  {'-':>9}  {'-':>6}"
    line = f"{ids}  {outcome.verdict:<12}  {numbers}  {record.result_id:<36}"
    if outcome.response.replayed:
        line += "  (replayed)"
    if result.degraded:  # the server's flag: one grid only, no red/blue cross-check
        line += f"  DEGRADED ({_grids_name(result)})"
    if result.verdict != Verdict.PASS and result.reason:
        line += f"  {result.reason}"
    return line.rstrip()


def json_line(outcome: RivetOutcome) -> str:
    rivet = outcome.rivet
    doc = {
        "line": rivet.line,
        "serial": rivet.serial,
        "part": rivet.part,
        "rivet": rivet.rivet,
        "request_id": rivet.request_id,
        "verdict": outcome.verdict,
        "attempts": outcome.attempts,
    }
    if outcome.response is not None:
        record = outcome.response.record
        result = record.result
        head = _has_head_points(result)
        doc.update({
            "result_id": record.result_id,
            "replayed": outcome.response.replayed,
            "reason": result.reason,
            "mean_height_um": result.mean_height_um if head else None,
            "max_abs_height_um": result.max_abs_height_um if head else None,
            "mean_uncertainty_um": result.mean_uncertainty_um if head else None,
            "tolerance_um": result.tolerance_um,
            "calibration_version": record.calibration_version,
            "grids": _grids_name(result),
            "degraded": result.degraded,
        })
    else:
        doc["error"] = {
            "code": outcome.error_code.name if outcome.error_code else None,
            "message": outcome.error_message if outcome.sent else "not sent: the server is unreachable",
        }
    doc["exit_code"] = outcome.exit_code
    return json.dumps(doc)


def summary(outcomes: List[RivetOutcome], code: int) -> str:
    count = {name: 0 for name in ("PASS", "FAIL", "INCONCLUSIVE", "ERROR", "NOT SENT")}
    for outcome in outcomes:
        count[outcome.verdict] = count.get(outcome.verdict, 0) + 1
    replayed = sum(1 for o in outcomes if o.response is not None and o.response.replayed)
    return (f"rivet_mes: {len(outcomes)} rivet(s): {count['PASS']} PASS, {count['FAIL']} FAIL, "
            f"{count['INCONCLUSIVE']} INCONCLUSIVE, {count['ERROR']} error(s), {count['NOT SENT']} not sent; "
            f"{replayed} replayed; exit {code}")


def run_order(stub, rivets: List[Rivet], args: argparse.Namespace, out: TextIO, log: TextIO,
              rng: Optional[random.Random] = None, sleep=None) -> int:
    """Measures every rivet in order; stops sending once the server stays unreachable."""
    rng = rng or random.Random()
    policy = policy_of(args)
    table = None if args.json else TableWriter(rivets, out)
    if table:
        table.header()
    outcomes: List[RivetOutcome] = []
    unreachable = False
    for rivet in rivets:
        if unreachable:
            outcome = RivetOutcome(rivet, sent=False)
        else:
            outcome = measure_rivet(stub, rivet, args, policy, log, rng, sleep)
            # The retries are used up: the next rivet would only wait as long again.
            unreachable = outcome.response is None and outcome.error_code in UNREACHABLE_CODES
        outcomes.append(outcome)
        if table:
            table.write(outcome)
        else:
            out.write(json_line(outcome) + "\n")
            out.flush()
    code = order_exit_code(outcomes)
    log.write(summary(outcomes, code) + "\n")
    return code


def main(argv: Optional[List[str]] = None, out: TextIO = sys.stdout, log: TextIO = sys.stderr) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)  # exits 2 on bad flags
    problem = check_args(args)
    if problem:
        log.write(f"rivet_mes: {problem}\n")
        return EXIT_BAD_INPUT
    try:
        rivets = read_work_order(args.work_order, args.order_id, args.mode, image_dir=args.image_dir)
    except WorkOrderError as error:
        log.write(f"rivet_mes: {args.work_order}: {error}\n")
        return EXIT_BAD_INPUT
    problem, detail = mes_transport.probe(args.address, uses_tls(args), args.tls_ca, args.tls_cert, args.tls_key)
    if problem in TRANSPORT_EXIT_CODES:
        log.write(f"rivet_mes: {args.address}: {mes_transport.explain(problem, detail)}; nothing was sent\n")
        return TRANSPORT_EXIT_CODES[problem]
    try:
        channel = make_channel(args)
    except OSError as error:
        log.write(f"rivet_mes: cannot read a TLS file: {error}\n")
        return EXIT_BAD_INPUT
    with channel:
        stub = measurement_service_pb2_grpc.MeasurementServiceStub(channel)
        try:
            return run_order(stub, rivets, args, out, log)
        except KeyboardInterrupt:
            # What was stored stays stored; the keys make a re-run pick up where this one stopped.
            log.write(f"rivet_mes: interrupted; re-run with --order-id {args.order_id} to finish the order "
                      "(rivets already stored are replayed, not stored twice)\n")
            return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())

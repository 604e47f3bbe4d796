"""rivet_mes without a server: requests, lines, JSON, exit codes, flag checks, a fake stub."""

import io
import json
import os
import random
import tempfile
import unittest

import grpc

import rivet_mes
from mes_retry_test import FakeRpcError
from mes_work_order import parse_work_order
from rivet.v1 import measurement_pb2, measurement_service_pb2

Verdict = measurement_pb2.MeasurementResult.Verdict


GridUse = measurement_pb2.MeasurementResult.GridUse


def response(verdict, mean=40.0, max_abs=44.0, u=2.5, result_id="id", replayed=False, reason="", points=50,
             grids=GridUse.BOTH_GRIDS, degraded=False):
    r = measurement_service_pb2.MeasureResponse(replayed=replayed)
    r.record.result_id = result_id
    r.record.calibration_version = 1
    res = r.record.result
    res.verdict = verdict
    res.mean_height_um = mean
    res.max_abs_height_um = max_abs
    res.mean_uncertainty_um = u
    res.rivet_point_count = points
    res.reason = reason
    res.tolerance_um = 100.0
    res.grids = grids
    res.degraded = degraded
    return r


class FakeStub:
    """Answers Capture and Measure from a script per rivet id: responses or status codes."""

    def __init__(self, script):
        self.script = {k: list(v) for k, v in script.items()}
        self.requests = []

    def _answer(self, request, timeout):
        self.requests.append((request, timeout))
        step = self.script[request.context.rivet_id].pop(0)
        if isinstance(step, grpc.StatusCode):
            raise FakeRpcError(step, f"fake {step.name}")
        return step

    Capture = _answer
    Measure = _answer


def args_for(*extra):
    return rivet_mes.parse_args(["order.csv", "--order-id", "WO-7", "--device", "RH-0001", "--attempts", "3",
                                 "--backoff-s", "0.01", *extra])


ORDER = "serial,part,rivet,x_mm,y_mm\nMSN1,P-200,R1,1.5,2.5\nMSN1,P-200,R2,,\nMSN1,P-200,R3,,\n"


def run(script, extra=(), order=ORDER):
    args = args_for(*extra)
    rivets = parse_work_order(order, args.order_id, args.mode, check_files=False)
    stub = FakeStub(script)
    out, log = io.StringIO(), io.StringIO()
    code = rivet_mes.run_order(stub, rivets, args, out, log, rng=random.Random(0), sleep=lambda s: None)
    return code, out.getvalue().splitlines(), log.getvalue(), stub


class RequestTest(unittest.TestCase):
    def test_capture_request_carries_context_key_and_options(self):
        args = args_for("--tolerance-um", "100", "--program", "A350", "--station", "ST4", "--operator", "op1")
        rivets = parse_work_order(ORDER, args.order_id, "capture", check_files=False)
        request = rivet_mes.build_request(rivets[0], args)
        self.assertIsInstance(request, measurement_service_pb2.CaptureRequest)
        c = request.context
        self.assertEqual((c.aircraft_program, c.aircraft_serial, c.part_number, c.rivet_id, c.device_id,
                          c.station, c.operator_id), ("A350", "MSN1", "P-200", "R1", "RH-0001", "ST4", "op1"))
        self.assertEqual(c.request_id, "WO-7/MSN1/P-200/R1")
        self.assertEqual((c.part_x_mm, c.part_y_mm), (1.5, 2.5))
        self.assertEqual(request.options.tolerance_um, 100.0)

    def test_unset_position_and_tolerance_stay_unset(self):
        args = args_for()
        rivets = parse_work_order(ORDER, args.order_id, "capture", check_files=False)
        request = rivet_mes.build_request(rivets[1], args)
        self.assertFalse(request.context.HasField("part_x_mm"))
        self.assertFalse(request.options.HasField("tolerance_um"))

    def test_measure_request_carries_the_frame(self):
        args = args_for("--mode", "measure", "--simulated")
        rivet = parse_work_order("serial,part,rivet,image\nS,P,R1,f.png\n", "WO-7", "measure", check_files=False)[0]
        request = rivet_mes.build_request(rivet, args, b"\x89PNG")
        self.assertIsInstance(request, measurement_service_pb2.MeasureRequest)
        self.assertEqual((request.image, request.simulated), (b"\x89PNG", True))


class OrderTest(unittest.TestCase):
    def test_all_pass_exits_zero_with_one_aligned_line_per_rivet(self):
        code, lines, log, stub = run({r: [response(Verdict.PASS, result_id=f"uuid-{r}")] for r in ("R1", "R2", "R3")})
        self.assertEqual(code, 0)
        self.assertEqual(len(lines), 4)  # header + 3 rivets
        self.assertTrue(lines[0].startswith("SERIAL"))
        self.assertEqual(len({line.index("PASS") for line in lines[1:]}), 1, lines)
        self.assertIn("uuid-R2", lines[2])
        self.assertIn("+40.0", lines[1])
        self.assertNotIn("(replayed)", "\n".join(lines))
        self.assertIn("3 PASS", log)
        self.assertEqual([req.context.rivet_id for req, _ in stub.requests], ["R1", "R2", "R3"])
        self.assertEqual(stub.requests[0][1], 30.0)  # the deadline of each call

    def test_fail_or_inconclusive_exits_one_and_replays_are_marked(self):
        for verdict in (Verdict.FAIL, Verdict.INCONCLUSIVE):
            code, lines, _, _ = run({
                "R1": [response(Verdict.PASS, replayed=True)],
                "R2": [response(verdict, reason="because", points=0)],
                "R3": [response(Verdict.PASS)],
            })
            self.assertEqual(code, 1, verdict)
            self.assertIn("(replayed)", lines[1])
            self.assertIn(Verdict.Name(verdict), lines[2])
            self.assertIn("because", lines[2])
            self.assertNotIn("+40.0", lines[2])  # no head points: no numbers

    def test_a_degraded_result_says_so_on_its_line(self):
        code, lines, _, _ = run({
            "R1": [response(Verdict.PASS)],
            "R2": [response(Verdict.PASS, grids=GridUse.BLUE_ONLY, degraded=True)],
            "R3": [response(Verdict.PASS)],
        })
        self.assertEqual(code, 0)  # degraded is not a failed rivet
        self.assertIn("DEGRADED (BLUE_ONLY)", lines[2])
        self.assertNotIn("DEGRADED", lines[1] + lines[3])

    def test_unavailable_is_retried_then_answered(self):
        code, lines, log, stub = run({
            "R1": [grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.UNAVAILABLE, response(Verdict.PASS)],
            "R2": [grpc.StatusCode.DEADLINE_EXCEEDED, response(Verdict.PASS, replayed=True)],
            "R3": [response(Verdict.PASS)],
        })
        self.assertEqual(code, 0, log)
        self.assertEqual(len(stub.requests), 6)
        self.assertEqual(log.count("retry "), 3)
        # Every retry sends the same idempotency key.
        self.assertEqual({req.context.request_id for req, _ in stub.requests[:3]}, {"WO-7/MSN1/P-200/R1"})

    def test_unreachable_stops_the_order_and_exits_three(self):
        code, lines, log, stub = run({"R1": [response(Verdict.PASS)], "R2": [grpc.StatusCode.UNAVAILABLE] * 3})
        self.assertEqual(code, 3)
        self.assertEqual(len(stub.requests), 4)  # R1 once, R2 three times, R3 never
        self.assertIn("UNAVAILABLE after 3 attempts", lines[2])
        self.assertIn("NOT SENT", lines[3])
        self.assertIn("1 not sent", log)

    def test_server_error_is_reported_per_rivet_and_exits_four(self):
        code, lines, _, stub = run({
            "R1": [grpc.StatusCode.FAILED_PRECONDITION],
            "R2": [response(Verdict.FAIL)],
            "R3": [grpc.StatusCode.INVALID_ARGUMENT],
        })
        self.assertEqual(code, 4)  # 4 wins over 2 and 1
        self.assertEqual(len(stub.requests), 3)  # not retried, and the order went on
        self.assertIn("FAILED_PRECONDITION: fake FAILED_PRECONDITION", lines[1])
        self.assertIn("INVALID_ARGUMENT", lines[3])

    def test_a_key_taken_by_another_frame_says_to_use_a_new_order_id(self):
        code, lines, _, _ = run({"R1": [grpc.StatusCode.ALREADY_EXISTS], "R2": [response(Verdict.PASS)],
                                 "R3": [response(Verdict.PASS)]})
        self.assertEqual(code, 4)
        self.assertIn("ALREADY_EXISTS: fake ALREADY_EXISTS (re-measuring a rivet needs a new --order-id)", lines[1])

    def test_json_lines(self):
        code, lines, _, _ = run({
            "R1": [response(Verdict.PASS, result_id="a")],
            "R2": [response(Verdict.FAIL, result_id="b", replayed=True, reason="too proud")],
            "R3": [grpc.StatusCode.INTERNAL],
        }, extra=("--json",))
        self.assertEqual(code, 4)
        docs = [json.loads(line) for line in lines]
        self.assertEqual(len(docs), 3)
        self.assertEqual((docs[0]["verdict"], docs[0]["result_id"], docs[0]["replayed"], docs[0]["line"]),
                         ("PASS", "a", False, 2))
        self.assertEqual(docs[0]["request_id"], "WO-7/MSN1/P-200/R1")
        self.assertEqual((docs[1]["verdict"], docs[1]["replayed"], docs[1]["reason"], docs[1]["exit_code"]),
                         ("FAIL", True, "too proud", 1))
        self.assertEqual((docs[0]["grids"], docs[0]["degraded"]), ("BOTH_GRIDS", False))
        self.assertEqual(docs[2]["error"]["code"], "INTERNAL")
        self.assertEqual(docs[2]["exit_code"], 4)


class ExitCodeTest(unittest.TestCase):
    def test_precedence(self):
        rivet = parse_work_order("serial,part,rivet\nS,P,R\n", "o", "capture")[0]

        def outcome(kind):
            if kind == "pass":
                return rivet_mes.RivetOutcome(rivet, response=response(Verdict.PASS))
            if kind == "fail":
                return rivet_mes.RivetOutcome(rivet, response=response(Verdict.FAIL))
            if kind == "none":
                return rivet_mes.RivetOutcome(rivet, response=response(Verdict.VERDICT_UNSPECIFIED))
            if kind == "unsent":
                return rivet_mes.RivetOutcome(rivet, sent=False)
            return rivet_mes.RivetOutcome(rivet, error_code=kind)

        cases = [
            ([], 0),
            (["pass", "pass"], 0),
            (["pass", "fail"], 1),
            (["fail", grpc.StatusCode.INVALID_ARGUMENT], 2),
            ([grpc.StatusCode.INVALID_ARGUMENT, grpc.StatusCode.ALREADY_EXISTS], 4),
            (["none"], 4),
            ([grpc.StatusCode.INTERNAL, grpc.StatusCode.DEADLINE_EXCEEDED], 3),
            (["fail", "unsent"], 3),
            # Issue 23 item 4: refused by policy has a code of its own, above a server error.
            ([grpc.StatusCode.PERMISSION_DENIED], 5),
            ([grpc.StatusCode.UNAUTHENTICATED, "fail"], 5),
            ([grpc.StatusCode.INTERNAL, grpc.StatusCode.PERMISSION_DENIED], 5),
            ([grpc.StatusCode.PERMISSION_DENIED, "unsent"], 3),
        ]
        for kinds, expected in cases:
            self.assertEqual(rivet_mes.order_exit_code([outcome(k) for k in kinds]), expected, kinds)


class MainTest(unittest.TestCase):
    """main() up to the point where it would connect: bad input exits 2 and sends nothing."""

    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.addCleanup(self.dir.cleanup)

    def write(self, name, text):
        path = os.path.join(self.dir.name, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def main(self, *argv):
        out, log = io.StringIO(), io.StringIO()
        # Port 1 on loopback: were anything sent, the test would see UNAVAILABLE (exit 3), not 2.
        # Given first, so that a test's own flags win.
        code = rivet_mes.main(["--address", "127.0.0.1:1", "--attempts", "1", *argv], out=out, log=log)
        return code, out.getvalue(), log.getvalue()

    def test_bad_csv_exits_two_with_file_and_line(self):
        order = self.write("order.csv", "serial,part,rivet\nS,P\n")
        code, out, log = self.main(order, "--order-id", "WO", "--device", "D")
        self.assertEqual((code, out), (2, ""))
        self.assertIn("order.csv: line 2: 2 field(s)", log)

    def test_bad_flags_exit_two(self):
        order = self.write("order.csv", "serial,part,rivet\nS,P,R\n")
        for extra, message in [
            (["--timeout", "0"], "--timeout 0 must be a positive"),
            (["--tolerance-um", "-5"], "--tolerance-um -5 must be positive"),
            (["--tls-cert", "c.pem"], "--tls-cert and --tls-key must be given together"),
            (["--tls-ca", "/no/such/ca.pem"], "--tls-ca '/no/such/ca.pem' does not exist"),
            (["--image-dir", self.dir.name], "--image-dir goes with --mode measure"),
            (["--mode", "measure", "--image-dir", "/no/such/dir"], "is not a folder"),
            (["--simulated"], "--simulated goes with --mode measure"),
            (["--attempts", "0"], "--attempts 0 must be at least 1"),
            (["--device", " "], "--device must name"),
        ]:
            code, out, log = self.main(order, "--order-id", "WO", "--device", "D", *extra)
            self.assertEqual((code, out), (2, ""), extra)
            self.assertIn(message, log, extra)

    def test_missing_required_flag_exits_two(self):
        order = self.write("order.csv", "serial,part,rivet\nS,P,R\n")
        with self.assertRaises(SystemExit) as raised, open(os.devnull, "w") as null:
            import contextlib
            with contextlib.redirect_stderr(null):
                rivet_mes.main([order, "--device", "D"])
        self.assertEqual(raised.exception.code, 2)

    def test_measure_mode_missing_frame_exits_two(self):
        order = self.write("order.csv", "serial,part,rivet,image\nS,P,R1,nope.png\n")
        code, _, log = self.main(order, "--order-id", "WO", "--device", "D", "--mode", "measure")
        self.assertEqual(code, 2)
        self.assertIn("line 2: frame", log)


if __name__ == "__main__":
    unittest.main()

"""The MES example (build/<preset>/python/rivet_mes.py) against a live rivetd.

By default the built rivetd is started on a free loopback port with a temporary database and a
simulated camera showing the nominal scene, and stopped at the end; when RIVET_TEST_ADDRESS is
set (the compose `integration` service), that server is used instead, and it must run a
simulated camera whose configured scene is `nominal` (docker/compose.yaml does). Device, part
and order ids are unique per run, so a shared server's earlier results do not matter.

The device is calibrated through the Calibrate RPC from frames `rivetctl simulate
--calibration-set` renders; measure mode sends frames `rivetctl simulate --scene` renders; both
are rendered once for the module (a render takes seconds). Three rivets per order: nominal
(+40 um) and flush (0 um) PASS, proud_150 (+150 um) FAILs at the 100 um tolerance, so an order
exits 1; in capture mode the third rivet names no scene, so the camera's own (nominal) is taken. Each order is run twice: the second run must replay
every rivet (same result ids) and the server must hold each rivet once. MesClientTlsTest starts
a rivetd of its own that requires client certificates (throw-away ones from openssl) and checks
--tls-ca / --tls-cert / --tls-key; it is skipped when RIVET_TEST_ADDRESS is set.
"""

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest
import uuid

BIN_DIR = os.environ.get("RIVET_BIN_DIR") or os.environ["RIVET_DEFAULT_BIN_DIR"]
PYTHON_DIR = os.environ.get("RIVET_PYTHON_DIR") or os.environ["RIVET_DEFAULT_PYTHON_DIR"]
sys.path.insert(0, PYTHON_DIR)

import grpc  # noqa: E402

from rivet.v1 import (  # noqa: E402
    calibration_pb2,
    calibration_pb2_grpc,
    measurement_pb2,
    measurement_service_pb2,
    measurement_service_pb2_grpc,
    system_pb2,
    system_pb2_grpc,
)

RIVET_MES = os.path.join(PYTHON_DIR, "rivet_mes.py")
RIVETCTL = os.path.join(BIN_DIR, "rivetctl")
SCENES = {"R1": "nominal", "R2": "proud_150", "R3": "flush"}  # measure mode's frames
CAPTURE_SCENES = {"R1": "nominal", "R2": "proud_150", "R3": ""}  # "": the camera's scene, nominal
EXPECTED = {"R1": "PASS", "R2": "FAIL", "R3": "PASS"}
SHARED = {}  # rendered once by setUpModule: "dir", "calibration-set", and a frame per rivet
Verdict = measurement_pb2.MeasurementResult.Verdict


def free_loopback_port():
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(argv, timeout=120):
    started = time.monotonic()
    done = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
    done.seconds = time.monotonic() - started
    # For assertion messages: what the program said.
    done.report = f"exit {done.returncode} in {done.seconds:.1f} s\nstdout:\n{done.stdout}\nstderr:\n{done.stderr}"
    return done


CHANNEL_OPTIONS = [("grpc.max_send_message_length", 64 << 20), ("grpc.max_receive_message_length", 64 << 20)]


def open_channel(address, credentials=None):
    if credentials is None:
        return grpc.insecure_channel(address, options=CHANNEL_OPTIONS)
    return grpc.secure_channel(address, credentials, options=CHANNEL_OPTIONS)


def wait_serving(address, limit_s=30.0, process=None, credentials=None):
    """True once GetServerInfo answers; False after limit_s or once `process` has exited. A
    fresh channel per try: one that saw "connection refused" waits out its reconnect backoff."""
    end = time.monotonic() + limit_s
    while time.monotonic() < end and (process is None or process.poll() is None):
        with open_channel(address, credentials) as channel:
            try:
                system_pb2_grpc.SystemServiceStub(channel).GetServerInfo(system_pb2.GetServerInfoRequest(), timeout=1)
                return True
            except grpc.RpcError:
                pass
        time.sleep(0.05)
    return False


class Server:
    """The built rivetd on a free loopback port with a database in `tmp`, simulated camera on
    the nominal scene; or, when `external_ok` and RIVET_TEST_ADDRESS is set, that server."""

    def __init__(self, tmp, extra_args=(), credentials=None, external_ok=True):
        self.process = None
        self.log_path = os.path.join(tmp, "rivetd.log")
        external = os.environ.get("RIVET_TEST_ADDRESS", "") if external_ok else ""
        if external:
            self.address = external
            if not wait_serving(external):
                raise RuntimeError(f"RIVET_TEST_ADDRESS={external} is not serving")
            return
        self.address = f"127.0.0.1:{free_loopback_port()}"
        self.database = os.path.join(tmp, "rivet.db")
        argv = [os.path.join(BIN_DIR, "rivetd"), "--listen", self.address, "--database",
                self.database, "--log-level", "warn", "--camera", "simulated",
                "--camera-scene", "nominal", *extra_args]
        with open(self.log_path, "w") as log:
            self.process = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT)
        if not wait_serving(self.address, process=self.process, credentials=credentials):
            self.stop()
            raise RuntimeError(f"{argv[0]} did not start serving on {self.address}:\n{self.log()}")

    def log(self):
        try:
            with open(self.log_path) as f:
                return f.read()[-4000:]
        except OSError:
            return "(no log)"

    def stop(self):
        if self.process is None:
            return None
        self.process.send_signal(signal.SIGTERM)
        try:
            code = self.process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.process.kill()
            code = self.process.wait()
        self.process = None
        return code


def setUpModule():
    SHARED["dir"] = tempfile.mkdtemp(prefix="rivet-mes-it-frames-")
    unittest.addModuleCleanup(shutil.rmtree, SHARED["dir"], True)
    SHARED["calibration-set"] = os.path.join(SHARED["dir"], "calibration-set")
    renders = [[RIVETCTL, "simulate", "--calibration-set", "preset:default", "-o", SHARED["calibration-set"]]]
    for rivet, scene in SCENES.items():
        SHARED[rivet] = os.path.join(SHARED["dir"], f"{scene}.png")
        renders.append([RIVETCTL, "simulate", "--scene", f"preset:{scene}", "-o", SHARED[rivet]])
    for argv in renders:
        done = run(argv)
        assert done.returncode == 0, done.report


def calibrate(channel, device):
    """Calibrates `device` through the Calibrate RPC from the default simulated head's frames."""
    cal_dir = SHARED["calibration-set"]
    with open(os.path.join(cal_dir, "target.json")) as f:
        target = json.load(f)
    with open(os.path.join(cal_dir, "pillars.png"), "rb") as f:
        pillars = f.read()
    with open(os.path.join(cal_dir, "flat.png"), "rb") as f:
        flat = f.read()
    request = calibration_pb2.CalibrateRequest(
        device_id=device, pillars_image=pillars, flat_image=flat, activate=True,
        target=calibration_pb2.TargetSpec(
            pillar_pitch_um=target["pillarPitchUm"], pillar_height_um=target["pillarHeightUm"],
            pillar_diameter_um=target["pillarDiameterUm"], rows=target["rows"], cols=target["cols"]))
    record = calibration_pb2_grpc.CalibrationServiceStub(channel).Calibrate(request, timeout=120)
    assert record.device_id == device and record.active, record


class LiveServerCase(unittest.TestCase):
    """A server with one calibrated device for the class; unique ids per run. The cleanups run
    even when setUpClass fails half-way, so no rivetd outlives the test."""

    server_args = ()  # more rivetd flags
    credentials = None  # grpc.ChannelCredentials of a TLS server
    admin_credentials = None  # those that may calibrate, when other than `credentials`
    external_ok = True  # may use RIVET_TEST_ADDRESS instead

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rivet-mes-it-")
        cls.addClassCleanup(shutil.rmtree, cls.tmp, True)
        cls.run_id = uuid.uuid4().hex[:8]
        cls.device = f"MES-IT-{cls.run_id}"
        cls.prepare()
        cls.server = Server(cls.tmp, cls.server_args, cls.credentials, cls.external_ok)
        cls.addClassCleanup(cls.stop_server)
        cls.channel = open_channel(cls.server.address, cls.credentials)
        cls.addClassCleanup(cls.channel.close)
        cls.measurements = measurement_service_pb2_grpc.MeasurementServiceStub(cls.channel)
        if cls.admin_credentials is None:
            calibrate(cls.channel, cls.device)
        else:
            with open_channel(cls.server.address, cls.admin_credentials) as admin:
                calibrate(admin, cls.device)

    @classmethod
    def prepare(cls):
        """Before the server starts, in cls.tmp: a subclass may set server_args and credentials."""

    @classmethod
    def stop_server(cls):
        code = cls.server.stop()
        if code not in (None, 0):
            raise AssertionError(f"rivetd exited with {code} on SIGTERM:\n{cls.server.log()}")

    def write_order(self, name, header, rows):
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write(header + "\n" + "".join(row + "\n" for row in rows))
        return path

    def rivet_mes(self, order, order_id, *extra):
        done = run([sys.executable, RIVET_MES, order, "--order-id", order_id, "--device", self.device,
                    "--address", self.server.address, "--station", "IT", "--operator", "mes_client_test",
                    *extra])
        # On failure the assertion messages show what the server logged, too.
        if self.server.process is not None:
            done.report += f"\nrivetd log:\n{self.server.log()}"
        return done

    def table(self, done):
        """{rivet: fields} of the table's rivet lines (header skipped)."""
        lines = done.stdout.splitlines()
        self.assertTrue(lines and lines[0].startswith("SERIAL"), done.report)
        rows = {}
        for line in lines[1:]:
            fields = line.split()
            rows[fields[2]] = fields
        return rows


class MesClientTest(LiveServerCase):
    # -- helpers

    def stored(self, part):
        response = self.measurements.ListMeasurements(measurement_service_pb2.ListMeasurementsRequest(
            filter=measurement_service_pb2.MeasurementFilter(part_number=part), page_size=1000), timeout=30)
        self.assertEqual(response.next_page_token, "")
        return list(response.records)

    def check_first_run(self, done, serial, part, order_id):
        self.assertEqual(done.returncode, 1, done.report)  # proud_150 FAILs
        rows = self.table(done)
        self.assertEqual(sorted(rows), sorted(EXPECTED), done.report)
        ids = {}
        for rivet, fields in rows.items():
            # serial part rivet verdict mean max U result_id [reason...]
            self.assertEqual(fields[:4], [serial, part, rivet, EXPECTED[rivet]], done.report)
            self.assertNotIn("(replayed)", fields, done.report)
            ids[rivet] = fields[7]
        self.assertAlmostEqual(float(rows["R1"][4]), 40.0, delta=10.0, msg=done.report)
        self.assertAlmostEqual(float(rows["R2"][4]), 150.0, delta=10.0, msg=done.report)
        self.assertGreater(float(rows["R2"][5]), 100.0, done.report)
        self.assertIn("1 FAIL", done.stderr)
        records = self.stored(part)
        self.assertEqual(sorted(r.result_id for r in records), sorted(ids.values()))
        for record in records:
            c = record.context
            self.assertEqual(c.request_id, f"{order_id}/{serial}/{part}/{c.rivet_id}")
            self.assertEqual((c.device_id, c.station, c.operator_id), (self.device, "IT", "mes_client_test"))
            self.assertEqual(Verdict.Name(record.result.verdict), EXPECTED[c.rivet_id])
        return ids

    def check_replay(self, done, ids, part):
        self.assertEqual(done.returncode, 1, done.report)
        docs = [json.loads(line) for line in done.stdout.splitlines()]
        self.assertEqual(len(docs), 3, done.report)
        for doc in docs:
            self.assertTrue(doc["replayed"], done.report)
            self.assertEqual(doc["result_id"], ids[doc["rivet"]], done.report)
            self.assertEqual(doc["verdict"], EXPECTED[doc["rivet"]], done.report)
        self.assertIn("3 replayed", done.stderr)
        # Nothing stored twice.
        self.assertEqual(len(self.stored(part)), 3)

    # -- the tests

    def test_capture_order_then_replay(self):
        serial, part, order_id = "MSN0001", f"CAP-{self.run_id}", f"WO-CAP-{self.run_id}"
        order = self.write_order("capture.csv", "serial,part,rivet,x_mm,y_mm,scene",
                                 [f"{serial},{part},{r},{10 * i}.0,5.0,{s}" for i, (r, s) in enumerate(CAPTURE_SCENES.items())])
        first = self.rivet_mes(order, order_id, "--mode", "capture", "--tolerance-um", "100")
        ids = self.check_first_run(first, serial, part, order_id)
        positions = {r.context.rivet_id: (r.context.part_x_mm, r.context.part_y_mm) for r in self.stored(part)}
        self.assertEqual(positions, {"R1": (0.0, 5.0), "R2": (10.0, 5.0), "R3": (20.0, 5.0)})

        again = self.rivet_mes(order, order_id, "--mode", "capture", "--tolerance-um", "100", "--json")
        self.check_replay(again, ids, part)

    def test_measure_order_then_replay(self):
        serial, part, order_id = "MSN0002", f"MEA-{self.run_id}", f"WO-MEA-{self.run_id}"
        order = self.write_order("measure.csv", "serial,part,rivet,image",
                                 [f"{serial},{part},{r},{SHARED[r]}" for r in SCENES])
        first = self.rivet_mes(order, order_id, "--mode", "measure", "--simulated", "--tolerance-um", "100")
        ids = self.check_first_run(first, serial, part, order_id)
        self.assertTrue(all(r.simulated for r in self.stored(part)))

        again = self.rivet_mes(order, order_id, "--mode", "measure", "--simulated", "--tolerance-um", "100",
                               "--json")
        self.check_replay(again, ids, part)

    def test_passing_order_exits_zero(self):
        part = f"OK-{self.run_id}"
        order = self.write_order("ok.csv", "serial,part,rivet,image", [f"MSN0003,{part},R1,{SHARED['R1']}"])
        done = self.rivet_mes(order, f"WO-OK-{self.run_id}", "--mode", "measure", "--tolerance-um", "100")
        self.assertEqual(done.returncode, 0, done.report)
        self.assertEqual(self.table(done)["R1"][3], "PASS", done.report)

    def test_device_without_calibration_exits_four(self):
        order = self.write_order("nocal.csv", "serial,part,rivet,image",
                                 [f"MSN0004,NOCAL-{self.run_id},R1,{SHARED['R1']}"])
        done = run([sys.executable, RIVET_MES, order, "--order-id", f"WO-NOCAL-{self.run_id}", "--mode", "measure",
                    "--device", f"NO-SUCH-{self.run_id}", "--address", self.server.address])
        self.assertEqual(done.returncode, 4, done.report)
        self.assertEqual(self.table(done)["R1"][3], "ERROR", done.report)
        self.assertIn("FAILED_PRECONDITION: ", done.stdout, done.report)

    def test_same_key_for_another_frame_exits_four_and_stores_nothing(self):
        # Measure compares the frame: re-using an order id with other frames is refused.
        serial, part, order_id = "MSN0006", f"KEY-{self.run_id}", f"WO-KEY-{self.run_id}"
        first = self.write_order("key1.csv", "serial,part,rivet,image", [f"{serial},{part},R1,{SHARED['R1']}"])
        done = self.rivet_mes(first, order_id, "--mode", "measure", "--tolerance-um", "100")
        self.assertEqual(done.returncode, 0, done.report)
        other = self.write_order("key2.csv", "serial,part,rivet,image", [f"{serial},{part},R1,{SHARED['R3']}"])
        done = self.rivet_mes(other, order_id, "--mode", "measure", "--tolerance-um", "100")
        self.assertEqual(done.returncode, 4, done.report)
        self.assertIn("ALREADY_EXISTS: ", done.stdout, done.report)
        self.assertIn("re-measuring a rivet needs a new --order-id", done.stdout)
        self.assertEqual(len(self.stored(part)), 1)

    def test_retries_until_a_late_server_answers(self):
        # A second rivetd on the same database (rivetd is stateless) starts a second after the
        # client: its first attempts find nothing listening, a later one is answered.
        if self.server.process is None:
            self.skipTest("needs the database of a rivetd of its own")
        port = free_loopback_port()
        order = self.write_order("late.csv", "serial,part,rivet,image", [f"MSN0007,LATE-{self.run_id},R1,{SHARED['R1']}"])
        client = subprocess.Popen(
            [sys.executable, RIVET_MES, order, "--order-id", f"WO-LATE-{self.run_id}", "--device", self.device,
             "--mode", "measure", "--address", f"127.0.0.1:{port}", "--attempts", "8", "--backoff-s", "0.2"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(1.0)
        late = subprocess.Popen([os.path.join(BIN_DIR, "rivetd"), "--listen", f"127.0.0.1:{port}", "--database",
                                 self.server.database, "--log-level", "warn"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            out, err = client.communicate(timeout=60)
        finally:
            late.send_signal(signal.SIGTERM)
            late.wait(timeout=20)
        report = f"exit {client.returncode}\nstdout:\n{out}\nstderr:\n{err}"
        self.assertEqual(client.returncode, 0, report)
        self.assertIn("UNAVAILABLE", err, report)
        self.assertIn("retry 1 of 7", err, report)
        self.assertRegex(out, r"R1\s+PASS", report)

    def test_unreachable_server_exits_three_and_sends_nothing_after(self):
        order = self.write_order("down.csv", "serial,part,rivet", ["S,P,R1", "S,P,R2"])
        done = run([sys.executable, RIVET_MES, order, "--order-id", "WO-DOWN", "--device", self.device,
                    "--address", f"127.0.0.1:{free_loopback_port()}", "--attempts", "3", "--backoff-s", "0.05"])
        self.assertEqual(done.returncode, 3, done.report)
        rows = self.table(done)
        self.assertIn("UNAVAILABLE", rows["R1"])
        self.assertEqual(rows["R2"][3:5], ["NOT", "SENT"])
        self.assertEqual(done.stderr.count("retry "), 2)
        self.assertLess(done.seconds, 10.0)


def make_certificates(folder):
    """A throw-away CA, a server certificate for 127.0.0.1 and two client certificates, the MES's
    (CN rivet-client) and the quality lead's who calibrates (CN rivet-admin), made by openssl."""
    key = ["-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"]
    paths = {name: os.path.join(folder, name) for name in
             ("ca.pem", "ca.key", "server.pem", "server.key", "client.pem", "client.key", "admin.pem", "admin.key")}

    def openssl(*argv):
        done = run(["openssl", *argv])
        assert done.returncode == 0, done.report

    openssl("req", "-x509", *key, "-keyout", paths["ca.key"], "-out", paths["ca.pem"], "-days", "2",
            "-subj", "/CN=rivet-test-ca")
    for who, extensions in (("server", "subjectAltName=IP:127.0.0.1\nextendedKeyUsage=serverAuth\n"),
                            ("client", "extendedKeyUsage=clientAuth\n"),
                            ("admin", "extendedKeyUsage=clientAuth\n")):
        csr, ext = os.path.join(folder, f"{who}.csr"), os.path.join(folder, f"{who}.ext")
        with open(ext, "w") as f:
            f.write(extensions)
        openssl("req", *key, "-keyout", paths[f"{who}.key"], "-out", csr, "-subj", f"/CN=rivet-{who}")
        openssl("x509", "-req", "-in", csr, "-CA", paths["ca.pem"], "-CAkey", paths["ca.key"], "-CAcreateserial",
                "-out", paths[f"{who}.pem"], "-days", "2", "-extfile", ext)
    return paths


@unittest.skipIf(os.environ.get("RIVET_TEST_ADDRESS"), "starts a rivetd of its own, with mutual TLS")
class MesClientTlsTest(LiveServerCase):
    """--tls-ca, --tls-cert and --tls-key against a rivetd that requires client certificates, with
    a policy as a plant would write it: the quality lead's certificate is admin (it calibrates the
    device), every other certificate of the CA, the MES's among them, operator."""

    external_ok = False

    @classmethod
    def prepare(cls):
        cls.certs = make_certificates(cls.tmp)

        def read(name):
            with open(cls.certs[name], "rb") as f:
                return f.read()

        policy = os.path.join(cls.tmp, "policy.json")
        with open(policy, "w") as f:
            json.dump({"version": 1, "default_role": "operator",
                       "identities": [{"cn": "rivet-admin", "role": "admin"}]}, f)
        cls.server_args = ("--tls-cert", cls.certs["server.pem"], "--tls-key", cls.certs["server.key"],
                           "--tls-client-ca", cls.certs["ca.pem"], "--policy", policy)
        cls.credentials = grpc.ssl_channel_credentials(read("ca.pem"), read("client.key"), read("client.pem"))
        cls.admin_credentials = grpc.ssl_channel_credentials(read("ca.pem"), read("admin.key"), read("admin.pem"))

    def order(self):
        return self.write_order("tls.csv", "serial,part,rivet,image", [f"MSN0005,TLS-{self.run_id},R1,{SHARED['R1']}"])

    def test_mutual_tls_order_passes(self):
        done = self.rivet_mes(self.order(), f"WO-TLS-{self.run_id}", "--mode", "measure", "--tls-ca", self.certs["ca.pem"],
                              "--tls-cert", self.certs["client.pem"], "--tls-key", self.certs["client.key"],
                              "--tolerance-um", "100")
        self.assertEqual(done.returncode, 0, done.report)
        self.assertEqual(self.table(done)["R1"][3], "PASS", done.report)

    def test_tls_failures_are_explained_with_their_exit_codes_and_nothing_is_sent(self):
        """Issue 23 item 4: what gRPC reports as UNAVAILABLE "Socket closed" (exit 3 after the retries,
        before) the client's probe tells apart: 5 for a client certificate required, 2 for TLS
        flags that do not fit the server; each says what to pass, and no rivet is sent."""
        ca = self.certs["ca.pem"]
        cases = (
            (["--tls-ca", ca], 5, "the server requires a client certificate (mutual TLS)"),
            ([], 2, "the server speaks TLS and this client spoke plaintext"),
            (["--tls-ca", self.certs["client.pem"], "--tls-cert", self.certs["client.pem"], "--tls-key",
              self.certs["client.key"]], 2, "the server's certificate does not verify against --tls-ca"),
        )
        for flags, code, words in cases:
            done = self.rivet_mes(self.order(), f"WO-TLS-NO-{self.run_id}", "--mode", "measure", *flags)
            self.assertEqual(done.returncode, code, done.report)
            self.assertIn(words, done.stderr, done.report)
            self.assertIn("nothing was sent", done.stderr, done.report)
            self.assertEqual(done.stdout, "", done.report)

if __name__ == "__main__":
    unittest.main()

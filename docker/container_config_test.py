"""docker/Dockerfile and docker/compose.yaml agree with each other and with the repository.

Building and running them takes tens of minutes (make image, make image-test: docker/image.sh,
docker/image-test.sh, not part of make test); this reads both in milliseconds and checks what a
typo would silently break: stage names, the port and the database folder on both sides, the
health condition the integration service waits for, the address it gives the suite, that every
RUN calls a script CI runs on the host too, and that make image tags what compose runs.
"""

import os
import re
import shlex
import unittest

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
# The RUN steps that are not host scripts, and why they may be: see the Dockerfile.
CONTAINER_ONLY_RUN = ("useradd ",)


def dockerfile_instructions(path):
    """[(stage, INSTRUCTION, arguments)] with continuation lines joined and comments dropped."""
    instructions, stage, pending = [], None, ""
    with open(path) as f:
        for raw in f:
            line = raw.rstrip("\n")
            if not pending and (not line.strip() or line.lstrip().startswith("#")):
                continue
            if line.endswith("\\"):
                pending += line[:-1] + " "
                continue
            line, pending = pending + line, ""
            keyword, _, arguments = line.strip().partition(" ")
            keyword = keyword.upper()
            if keyword == "FROM":
                match = re.match(r"(\S+)(?:\s+AS\s+(\S+))?", arguments.strip(), re.IGNORECASE)
                stage = match.group(2) or match.group(1)
            instructions.append((stage, keyword, arguments.strip()))
    return instructions


class ContainerConfigTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(os.path.join(HERE, "compose.yaml")) as f:
            cls.compose = yaml.safe_load(f)
        cls.instructions = dockerfile_instructions(os.path.join(HERE, "Dockerfile"))
        cls.stages = {}
        for stage, keyword, arguments in cls.instructions:
            if keyword == "FROM":
                cls.stages[stage] = arguments.split()[0]
        cls.env = {}
        for stage, keyword, arguments in cls.instructions:
            if keyword == "ENV" and stage == "runtime":
                for name, value in re.findall(r"(\w+)=(\S+)", arguments):
                    cls.env[name] = value
        with open(os.path.join(ROOT, "Makefile")) as f:
            cls.makefile = f.read()

    def of_stage(self, stage, keyword):
        return [arguments for s, k, arguments in self.instructions if s == stage and k == keyword]

    def service(self, name):
        services = self.compose.get("services", {})
        self.assertIn(name, services, f"compose.yaml has no service '{name}'")
        return services[name]

    # -- the Dockerfile

    def test_stages_and_bases(self):
        self.assertEqual(self.stages.get("builder"), "debian:12")
        self.assertEqual(self.stages.get("test"), "builder")
        self.assertEqual(self.stages.get("runtime"), "debian:12-slim")

    def test_every_run_is_a_host_script_or_ctest(self):
        for stage, keyword, arguments in self.instructions:
            if keyword != "RUN" or arguments.startswith(CONTAINER_ONLY_RUN):
                continue
            words = [w for w in shlex.split(arguments) if not w.startswith("--mount=")]
            program = words[0]
            if program == "ctest":
                # make test, which CI runs, is `ctest --preset PRESET`.
                self.assertIn("ctest --preset", self.makefile)
                continue
            script = os.path.basename(program)
            self.assertTrue(program.endswith(".sh") and os.access(os.path.join(HERE, script), os.X_OK),
                            f"RUN {arguments}: not an executable script of docker/")
            self.assertIn(f"docker/{script}", self.makefile,
                          f"RUN {arguments}: docker/{script} is not run by make (hence not by CI)")
            for word in words[1:]:
                if word.endswith(".txt"):
                    self.assertTrue(os.path.isfile(os.path.join(HERE, os.path.basename(word))), word)

    def test_the_only_mount_is_the_compilers_cache_on_the_build(self):
        # A cache mount holds no input of the build (ccache hashes every one it answers for);
        # a bind or secret mount would make the image depend on the machine that built it.
        mounts = []
        for stage, keyword, arguments in self.instructions:
            if keyword == "RUN":
                for word in shlex.split(arguments):
                    if word.startswith("--mount="):
                        mounts.append((stage, dict(f.split("=", 1) for f in word[len("--mount="):].split(",")),
                                       arguments))
        self.assertEqual(len(mounts), 1, mounts)
        stage, mount, arguments = mounts[0]
        self.assertEqual(stage, "builder")
        self.assertEqual(mount.get("type"), "cache")
        self.assertEqual(mount.get("target"), "/root/.cache/ccache")  # ccache's default for root
        self.assertIn("docker/build.sh", arguments)
        with open(os.path.join(HERE, "packages.txt")) as f:
            self.assertIn("ccache", f.read().split())

    def test_copied_files_exist(self):
        for stage, keyword, arguments in self.instructions:
            if keyword != "COPY" or "--from=" in arguments:
                continue
            sources = [w for w in shlex.split(arguments) if not w.startswith("--")][:-1]
            for source in sources:
                self.assertTrue(os.path.exists(os.path.join(ROOT, source)), f"COPY {source}: no such file")

    def test_runtime_installs_the_runtime_list_and_runs_as_rivet(self):
        runs = " ".join(self.of_stage("runtime", "RUN"))
        self.assertIn("install-deps.sh", runs)
        self.assertIn("runtime-packages.txt", runs)
        self.assertEqual(self.of_stage("runtime", "USER"), ["rivet"])
        self.assertIn("useradd", runs)

    def test_runtime_listens_everywhere_and_keeps_the_database_on_its_volume(self):
        self.assertTrue(self.env.get("RIVETD_LISTEN", "").startswith("0.0.0.0:"), self.env)
        database_dir = os.path.dirname(self.env.get("RIVETD_DATABASE", ""))
        self.assertIn(database_dir, " ".join(self.of_stage("runtime", "VOLUME")))
        self.assertEqual(self.of_stage("runtime", "ENTRYPOINT"), ['["rivetd"]'])

    def test_runtime_image_never_allows_plaintext_beyond_loopback_by_itself(self):
        # Without TLS rivetd then refuses to start on 0.0.0.0: a deployment must choose.
        self.assertNotIn("RIVETD_ALLOW_INSECURE_REMOTE", self.env)
        self.assertNotIn("--allow-insecure-remote", " ".join(self.of_stage("runtime", "ENTRYPOINT")))

    def test_healthcheck_is_rivetctl_health(self):
        checks = self.of_stage("runtime", "HEALTHCHECK")
        self.assertEqual(len(checks), 1)
        self.assertRegex(checks[0], r"CMD rivetctl .*\bhealth\b")
        copied = " ".join(self.of_stage("runtime", "COPY"))
        self.assertIn("bin/rivetctl", copied)
        self.assertIn("bin/rivetd", copied)

    def test_dockerignore_keeps_host_builds_out(self):
        with open(os.path.join(ROOT, ".dockerignore")) as f:
            ignored = f.read().split()
        self.assertIn("build/", ignored)

    # -- compose.yaml

    def test_services_build_existing_stages_from_the_repository(self):
        for name in ("rivetd", "integration"):
            build = self.service(name)["build"]
            context = os.path.normpath(os.path.join(HERE, build["context"]))
            self.assertEqual(context, ROOT, name)
            self.assertTrue(os.path.isfile(os.path.join(context, build["dockerfile"])), name)
            self.assertIn(build["target"], self.stages, name)
        self.assertEqual(self.service("rivetd")["build"]["target"], "runtime")

    def test_rivetd_database_on_a_named_volume(self):
        rivetd = self.service("rivetd")
        database = rivetd.get("environment", {}).get("RIVETD_DATABASE", self.env["RIVETD_DATABASE"])
        mounts = {}
        for volume in rivetd.get("volumes", []):
            source, target = volume.split(":")[:2]
            mounts[target] = source
        source = mounts.get(os.path.dirname(database))
        self.assertIsNotNone(source, f"no volume at {os.path.dirname(database)}: {mounts}")
        self.assertIn(source, self.compose.get("volumes", {}), "the volume must be a named one")

    def test_rivetd_plaintext_beyond_loopback_only_with_the_port_on_the_hosts_loopback(self):
        rivetd = self.service("rivetd")
        if str(rivetd.get("environment", {}).get("RIVETD_ALLOW_INSECURE_REMOTE", "")) not in ("1", "true"):
            return
        for port in rivetd.get("ports", []):
            self.assertTrue(str(port).startswith("127.0.0.1:"), f"{port}: published beyond the host's loopback")

    def test_rivetd_runs_the_simulated_camera_the_suite_expects(self):
        command = self.service("rivetd")["command"]
        self.assertEqual(command[command.index("--camera") + 1], "simulated")
        self.assertEqual(command[command.index("--camera-scene") + 1], "nominal")

    def test_rivetd_healthcheck_uses_rivetctl_on_the_listening_port(self):
        rivetd = self.service("rivetd")
        port = rivetd.get("environment", {}).get("RIVETD_LISTEN", self.env["RIVETD_LISTEN"]).rsplit(":", 1)[1]
        test = " ".join(rivetd["healthcheck"]["test"])
        self.assertRegex(test, rf"rivetctl --address 127\.0\.0\.1:{port} .*health")

    def test_integration_waits_for_healthy_rivetd_and_targets_it(self):
        integration = self.service("integration")
        self.assertEqual(integration["depends_on"]["rivetd"]["condition"], "service_healthy")
        address = integration["environment"]["RIVET_TEST_ADDRESS"]
        host, port = address.rsplit(":", 1)
        self.assertEqual(host, "rivetd")
        listen = self.service("rivetd").get("environment", {}).get("RIVETD_LISTEN", self.env["RIVETD_LISTEN"])
        self.assertEqual(port, listen.rsplit(":", 1)[1])
        command = integration["command"]
        self.assertEqual(command[0], "ctest")
        self.assertEqual(command[command.index("-L") + 1], "integration")


    def test_rivetd_published_on_the_port_it_listens_on(self):
        rivetd = self.service("rivetd")
        port = rivetd.get("environment", {}).get("RIVETD_LISTEN", self.env["RIVETD_LISTEN"]).rsplit(":", 1)[1]
        exposed = self.of_stage("runtime", "EXPOSE")
        self.assertEqual(exposed, [port])
        for published in rivetd.get("ports", []):
            self.assertEqual(str(published).rsplit(":", 1)[1], port, published)

    # -- make image, make image-test (docker/image.sh, docker/image-test.sh)

    def test_make_image_builds_what_compose_runs(self):
        self.assertRegex(self.makefile, r"\nimage:\n\t@docker/image\.sh\n")
        self.assertRegex(self.makefile, r"\nimage-test:\n\t@docker/image-test\.sh\n")
        with open(os.path.join(HERE, "image.sh")) as f:
            builds = dict(re.findall(r"^build (\S+) (\S+)$", f.read(), re.MULTILINE))
        for name in ("rivetd", "integration"):
            service = self.service(name)
            self.assertEqual(builds.get(service["build"]["target"]), service["image"], name)
        with open(os.path.join(HERE, "image-test.sh")) as f:
            image_test = f.read()
        self.assertIn(f"runtime_image={self.service('rivetd')['image']}\n", image_test)
        self.assertIn(f"test_image={self.service('integration')['image']}\n", image_test)
        self.assertIn("RIVET_HOST_PORT", " ".join(self.service("rivetd")["ports"]))


if __name__ == "__main__":
    unittest.main()

#!/usr/bin/env bash
# make image-test: runs the images `make image` built as docker/compose.yaml wires them (compose
# project rivet-image-test, the port published on the host's loopback only) and checks what an
# operator expects of them; every check prints PASS or FAIL, and any FAIL fails the run (exit 1).
#   - rivetd runs as the image's non-root user (uid 10001);
#   - the image's HEALTHCHECK turns healthy;
#   - the host's rivetctl (build/release/bin/rivetctl) gets SERVING through the published port;
#   - SIGTERM (docker/podman stop) stops it cleanly (exit 0) within 10 s, measured;
#   - a result stored before a restart of the container is there after it, and after the
#     container is removed and made anew on the same volume (the database lives on the volume);
#   - the runtime image carries no compiler, and its size;
#   - the integration suite passes inside the test container against the container's rivetd.
# Everything it made (containers, the volume, the network) is removed at the end, also on failure.
# Podman runs the health check only when asked on hosts without systemd (it schedules it with
# systemd timers), so there the script runs it as the timer would, every 2 s, until it reports.
set -euo pipefail
source "$(dirname "$0")/engine.sh"
cd "$root"
started=$(date +%s)
project=rivet-image-test
compose_file=docker/compose.yaml
runtime_image=rivet/rivetd:dev
test_image=rivet/rivet-test:dev
rivetctl=build/release/bin/rivetctl
work=$(mktemp -d /tmp/rivet-image-test.XXXXXX)
logs=build/image
mkdir -p "$logs"
failures=0

# The images it runs: built here when missing (docker/image.sh, tens of minutes the first time).
for image in "$runtime_image" "$test_image"; do
  if ! "$engine" image inspect "$image" >/dev/null 2>&1; then
    echo "image-test: no image $image; building the images (docker/image.sh)"
    docker/image.sh
    break
  fi
done
if [ ! -x "$rivetctl" ]; then
  echo "image-test: building the host's rivetctl"
  docker/install-deps.sh
  [ -f build/release/build.ninja ] || cmake --preset release >/dev/null
  cmake --build build/release --target rivetctl --parallel "${JOBS:-$(nproc)}" >/dev/null
fi

# A free port of the host's loopback for compose's published port (RIVET_HOST_PORT).
port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export RIVET_HOST_PORT=$port
address=127.0.0.1:$port
compose() { "${compose[@]}" -p "$project" -f "$compose_file" "$@"; }

teardown() {
  local status=$?
  compose down -v >"$work/down.log" 2>&1 || true
  # podman-compose 1.0.3 leaves the project's network behind.
  if [ "$engine" = podman ] && podman network exists "${project}_default" 2>/dev/null; then
    podman network rm "${project}_default" >/dev/null || true
  fi
  local left
  left=$("$engine" ps -a -q --filter "label=com.docker.compose.project=$project"; "$engine" volume ls -q --filter "label=com.docker.compose.project=$project")
  [ -z "$left" ] || echo "image-test: left behind after teardown: $left" >&2
  rm -rf "$work"
  exit "$status"
}
trap teardown EXIT

pass() { printf 'PASS  %s\n' "$*"; }
fail() {
  printf 'FAIL  %s\n' "$*"
  failures=$((failures + 1))
}
rivetd_container() {
  "$engine" ps -q --filter "label=com.docker.compose.project=$project" --filter "label=com.docker.compose.service=rivetd" | head -1
}
health_status() {
  "$engine" inspect --format '{{json .State}}' "$1" | python3 -c \
    'import json, sys; s = json.load(sys.stdin); print((s.get("Health") or s.get("Healthcheck") or {}).get("Status", "none"))'
}
# Waits (60 s at most) for the container's health check to report healthy.
wait_healthy() {
  local container=$1 status=starting
  for _ in $(seq 1 30); do
    [ "$engine" = podman ] && podman healthcheck run "$container" >/dev/null 2>&1 || true
    status=$(health_status "$container")
    [ "$status" = healthy ] && return 0
    sleep 2
  done
  echo "health: $status after 60 s" >&2
  return 1
}
up_rivetd() {
  compose up -d rivetd >"$work/up.log" 2>&1 || {
    cat "$work/up.log" >&2
    return 1
  }
}

echo "image-test: $engine, project $project, rivetd published on $address"
up_rivetd
container=$(rivetd_container)
[ -n "$container" ] || {
  echo "image-test: compose started no rivetd container" >&2
  exit 1
}

# -- health: the image's check, then the host's client through the published port
health_started=$(date +%s.%N)
if wait_healthy "$container"; then
  pass "HEALTHCHECK healthy ($(python3 -c "import time; print('%.1f' % (time.time() - $health_started))") s after start)"
else
  fail "HEALTHCHECK never turned healthy"
  "$engine" logs "$container" 2>&1 | tail -20
  exit 1
fi
if answer=$("$rivetctl" --address "$address" --timeout 5 health 2>&1) && [[ "$answer" == *SERVING* ]]; then
  pass "host rivetctl health on $address: $answer"
else
  fail "host rivetctl health on $address: $answer"
fi

# -- the user rivetd runs as
uid=$("$engine" exec "$container" id -u)
process_user=$("$engine" top "$container" user comm | awk '$2 == "rivetd" {print $1}')
if [ "$uid" = 10001 ] && [ "$process_user" = rivet ]; then
  pass "runs as uid $uid (rivetd's process: user $process_user)"
else
  fail "runs as uid '$uid', rivetd's process as '$process_user' (want 10001, rivet)"
fi

# -- a stored result, then SIGTERM, a restart, and a new container on the same volume
"$rivetctl" simulate --calibration-set preset:default -o "$work/calibration" >/dev/null
device=IMG-TEST-01
part=IMAGE-TEST-$$
"$rivetctl" --address "$address" calibrate --pillars "$work/calibration/pillars.png" \
  --flat "$work/calibration/flat.png" --target "$work/calibration/target.json" --device-id "$device" >/dev/null
"$rivetctl" --address "$address" capture --device "$device" --serial MSN-IMAGE-TEST --part "$part" \
  --rivet R01 --request-id "image-test/$$" --json >"$work/capture.json"
result_id=$(python3 -c 'import json, sys; r = json.load(open(sys.argv[1]))["record"]; print(r.get("resultId") or r["result_id"])' "$work/capture.json")
stored() { "$rivetctl" --address "$address" history --part "$part" --format json 2>/dev/null | grep -c "$result_id" || true; }
[ "$(stored)" = 1 ] || fail "the captured result $result_id is not in the history before the restart"

stop_started=$(date +%s.%N)
"$engine" stop -t 10 "$container" >/dev/null
stop_s=$(python3 -c "import time; print('%.2f' % (time.time() - $stop_started))")
exit_code=$("$engine" inspect --format '{{.State.ExitCode}}' "$container")
if [ "$exit_code" = 0 ] && python3 -c "import sys; sys.exit(0 if $stop_s < 10 else 1)" \
  && "$engine" logs "$container" 2>&1 | grep -q 'rivetd stopped'; then
  pass "SIGTERM: stopped cleanly in $stop_s s (exit 0, 'rivetd stopped' logged)"
else
  fail "SIGTERM: exit code $exit_code after $stop_s s (want 0 within 10 s, and 'rivetd stopped' in the log)"
fi
"$engine" start "$container" >/dev/null
wait_healthy "$container" || fail "not healthy again after the restart"
if [ "$(stored)" = 1 ]; then
  pass "the result stored before the restart ($result_id) is there after it"
else
  fail "the result stored before the restart ($result_id) is gone after it"
fi
"$engine" stop -t 10 "$container" >/dev/null
"$engine" rm "$container" >/dev/null
up_rivetd
new_container=$(rivetd_container)
wait_healthy "$new_container" || fail "the new container never turned healthy"
if [ "$new_container" != "$container" ] && [ "$(stored)" = 1 ]; then
  pass "a new container ($new_container) on the same volume still has the result"
else
  fail "a new container ($new_container, was $container) on the same volume: result $result_id found $(stored) times"
fi
container=$new_container

# -- what the runtime image carries
compilers=$("$engine" run --rm --entrypoint sh "$runtime_image" -c \
  'for tool in gcc g++ cc c++ cpp clang clang++ ld as make cmake; do command -v "$tool" || true; done;
   dpkg-query -W -f "\${Package} " gcc-12 g++-12 cpp-12 binutils clang 2>/dev/null || true')
size_mb=$(($("$engine" image inspect --format '{{.Size}}' "$runtime_image") / 1000000))
if [ -z "$compilers" ]; then
  pass "no compiler in $runtime_image ($size_mb MB)"
else
  fail "$runtime_image ($size_mb MB) carries: $compilers"
fi

# -- the integration suite inside the test container, against the container's rivetd
# podman-compose 1.0.3's `run` exits 0 whatever the command's status, so ctest's own summary
# line is required too: "100% tests passed, 0 tests failed out of N".
suite_started=$(date +%s)
suite_log=$logs/integration.log
suite_status=0
compose run -T --rm integration >"$suite_log" 2>&1 || suite_status=$?
summary=$(grep -E '^[0-9]+% tests passed' "$suite_log" | tail -1)
if [ "$suite_status" = 0 ] && [[ "$summary" == "100% tests passed, 0 tests failed"* ]]; then
  pass "integration suite in $test_image against rivetd:50051: $summary ($(($(date +%s) - suite_started)) s)"
else
  grep -E 'Failed|\*\*\*|tests passed|tests failed' "$suite_log" | tail -30
  fail "integration suite in $test_image against rivetd:50051: exit $suite_status, '${summary:-no ctest summary}' ($(($(date +%s) - suite_started)) s, log $suite_log)"
fi

echo "image-test: $failures check(s) failed; done in $(($(date +%s) - started)) s ($engine)"
[ "$failures" -eq 0 ]

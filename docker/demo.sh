#!/usr/bin/env bash
# make demo: the main job end to end on the embedded defaults (SQLite file, simulated camera).
# Starts rivetd in the background, runs each step that exists in this build, stops the server.
set -euo pipefail
build_dir=${1:-build/release}
bin="$build_dir/bin"
out=${DEMO_OUT:-out/demo}
port=${DEMO_PORT:-50561}
address="127.0.0.1:$port"
rm -rf "$out"
mkdir -p "$out/frames"

step() { printf '\n== %s\n' "$*"; }

step "starting rivetd on $address (database $out/rivet.db, log $out/rivetd.log)"
"$bin/rivetd" --listen "$address" --database "$out/rivet.db" >"$out/rivetd.log" 2>&1 &
server_pid=$!
trap 'kill "$server_pid" 2>/dev/null || true' EXIT
for _ in $(seq 1 100); do
  if "$bin/rivetctl" --address "$address" --timeout 1 health >/dev/null 2>&1; then break; fi
  sleep 0.1
done
"$bin/rivetctl" --address "$address" health
"$bin/rivetctl" --address "$address" info

step "simulating the calibration frames of a measuring head (pillar target and flat plate)"
"$bin/rivetctl" simulate --calibration-set preset:default -o "$out/calibration-set"

step "calibrating the head offline from those frames"
"$bin/rivetctl" calibrate --pillars "$out/calibration-set/pillars.png" --flat "$out/calibration-set/flat.png" \
  --target "$out/calibration-set/target.json" --device-id SIM-0001 -o "$out/calibration.json"

step "simulating rivet frames with their ground truth"
for preset in nominal proud_150 sunk_60 tilted_head; do
  "$bin/rivetctl" simulate --scene "preset:$preset" -o "$out/frames/$preset.png" --truth "$out/frames/$preset.truth.json"
done
echo "(measuring these frames and storing the results comes with the measurement pipeline and the service)"

step "stopping rivetd"
kill -TERM "$server_pid"
wait "$server_pid"
trap - EXIT
echo "rivetd stopped cleanly; outputs in $out/"

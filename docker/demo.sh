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

step "simulating a dozen rivets (some good, some out of tolerance) with their ground truth"
presets="nominal flush proud_150 sunk_60 tilted_head domed fuselage off_centre paint_boundary raw_glitter red_wrap sunk_150"
for preset in $presets; do
  "$bin/rivetctl" simulate --scene "preset:$preset" -o "$out/frames/$preset.png" --truth "$out/frames/$preset.truth.json" >/dev/null
done
echo "wrote $(echo $presets | wc -w) frames and truths to $out/frames/"

step "measuring each rivet offline (default method), overlays in $out/overlays/"
mkdir -p "$out/overlays"
for preset in $presets; do
  truth=$(python3 -c "import json; t = json.load(open('$out/frames/$preset.truth.json')); print('%.1f um, %s' % (t['meanHeightUm'], t['expectedVerdict']))")
  echo "-- $preset (truth: mean $truth)"
  "$bin/rivetctl" measure --calibration "$out/calibration.json" --overlay "$out/overlays/$preset.png" \
    "$out/frames/$preset.png"
done
echo "(storing results and per-part statistics come with the service, issue 5)"

step "stopping rivetd"
kill -TERM "$server_pid"
wait "$server_pid"
trap - EXIT
echo "rivetd stopped cleanly; outputs in $out/"

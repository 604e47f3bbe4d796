#!/usr/bin/env bash
# make demo: the main job end to end on the embedded defaults (SQLite file, simulated camera).
# Starts rivetd in the background, runs each step that exists in this build, stops the server.
set -euo pipefail
build_dir=${1:-build/release}
bin="$build_dir/bin"
out=${DEMO_OUT:-out/demo}
port=${DEMO_PORT:-50561}
address="127.0.0.1:$port"
metrics_address="127.0.0.1:${DEMO_METRICS_PORT:-9464}"
rm -rf "$out"
mkdir -p "$out/frames"

step() { printf '\n== %s\n' "$*"; }

step "starting rivetd on $address (database $out/rivet.db, log $out/rivetd.log, metrics http://$metrics_address/metrics)"
"$bin/rivetd" --listen "$address" --database "$out/rivet.db" --camera simulated --camera-scene nominal \
  --archive-images --metrics-listen "$metrics_address" >"$out/rivetd.log" 2>&1 &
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

step "calibrating the head on the server: a stored, versioned, active calibration"
"$bin/rivetctl" --address "$address" calibrate --pillars "$out/calibration-set/pillars.png" \
  --flat "$out/calibration-set/flat.png" --target "$out/calibration-set/target.json" --device-id SIM-0001
"$bin/rivetctl" --address "$address" calibrations list

step "measuring the same rivets on the server: part D5347001-200 of MSN0421, each result stored"
index=0
for preset in $presets; do
  index=$((index + 1))
  rivet=$(printf 'R%02d' "$index")
  "$bin/rivetctl" --address "$address" measure --device SIM-0001 --program A350 --serial MSN0421 \
    --part D5347001-200 --rivet "$rivet" --x-mm $((index % 4 * 25)) --y-mm $((index / 4 * 25)) \
    --request-id "demo-order-1/$rivet" "$out/frames/$preset.png"
done

step "a retry of the same job (same request id) is answered from the database, nothing stored twice"
"$bin/rivetctl" --address "$address" measure --device SIM-0001 --serial MSN0421 --part D5347001-200 \
  --rivet R01 --request-id demo-order-1/R01 "$out/frames/nominal.png"

step "capturing one more rivet with the server's (simulated) camera"
"$bin/rivetctl" --address "$address" capture --device SIM-0001 --serial MSN0421 --part D5347001-200 --rivet R13 \
  --x-mm 75 --y-mm 75

step "history of the part (newest first)"
"$bin/rivetctl" --address "$address" history --part D5347001-200 --limit 5

step "tolerance statistics of the part"
"$bin/rivetctl" --address "$address" stats D5347001-200

if "$bin/rivetctl" --help | grep -q '^  report '; then
  step "the part report a quality engineer opens"
  "$bin/rivetctl" --address "$address" report D5347001-200 -o "$out/report"
fi

step "the server's metrics (all of them in $out/metrics.txt)"
python3 -c "import sys, urllib.request; sys.stdout.write(urllib.request.urlopen('http://$metrics_address/metrics', timeout=5).read().decode())" \
  >"$out/metrics.txt"
grep -E '^(grpc_server_handled_total|rivet_frames_measured_total|rivet_pattern_offset_across_px|rivet_admission_(in_flight|queued))[{ ]' \
  "$out/metrics.txt"

step "stopping rivetd"
kill -TERM "$server_pid"
wait "$server_pid"
trap - EXIT
echo "rivetd stopped cleanly; outputs in $out/"

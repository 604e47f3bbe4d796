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
mkdir -p "$out"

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

step "stopping rivetd"
kill -TERM "$server_pid"
wait "$server_pid"
trap - EXIT
echo "rivetd stopped cleanly; outputs in $out/"

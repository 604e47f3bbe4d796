#!/usr/bin/env bash
# Runs every libFuzzer target of a fuzz build, each for FUZZ_SECONDS (default 60), FUZZ_JOBS of
# them at a time (default 1: one core), and prints per target the inputs executed, executions per
# second, coverage and what it found (crash, timeout, out-of-memory or leak files).
#   make fuzz   FUZZ_SECONDS=60, one at a time, the fuzz build's own seeds
#   make test   FUZZ_SECONDS=20, two at a time, the seeds the release build wrote (FUZZ_SEEDS),
#               and a fresh corpus each time (FUZZ_FRESH_CORPUS=1)
# The corpus found so far is kept in BUILD/fuzz/corpus/<target> and grows from run to run (libFuzzer
# first runs every input of it, which max_total_time does not bound: 2,000 scene inputs took 48 s,
# hence the fresh one, BUILD/fuzz/corpus-short/<target>, for the short runs); the
# seeds are FUZZ_SEEDS/<target> (default BUILD/fuzz/seeds; tests/fuzz/fuzz_seeds.cc writes them),
# and the kept crash files of tests/fuzz/regressions/<target> are run too. Exits 1 when any
# target found anything: reproduce with `BUILD/fuzz/<target> FILE`, then make the file a unit
# test beside the parser.
set -euo pipefail
build_dir=${1:-build/fuzz}
seconds=${FUZZ_SECONDS:-60}
jobs=${FUZZ_JOBS:-1}
seeds_dir=${FUZZ_SEEDS:-$build_dir/fuzz/seeds}
corpus_root="$build_dir/fuzz/corpus"
if [ "${FUZZ_FRESH_CORPUS:-0}" = 1 ]; then
  corpus_root="$build_dir/fuzz/corpus-short"
  rm -rf "$corpus_root"
fi
regressions_dir="$(cd "$(dirname "$0")" && pwd)/regressions"
shopt -s nullglob
targets=("$build_dir"/fuzz/*_fuzz)
if [ ${#targets[@]} -eq 0 ]; then
  echo "no fuzz targets in $build_dir/fuzz (build the fuzz preset first: make fuzz)" >&2
  exit 2
fi
if [ ! -d "$seeds_dir" ]; then
  echo "no seed corpora in $seeds_dir (the release build writes them: make build)" >&2
  exit 2
fi
summaries="$build_dir/fuzz/summaries"
rm -rf "$summaries"
mkdir -p "$summaries"

# One target: its summary line into $summaries/<name>.
run_one() {
  local target=$1 name corpus artifacts log start status elapsed executions per_second coverage summary
  name=$(basename "$target")
  corpus="$corpus_root/$name"
  artifacts="$build_dir/fuzz/artifacts/$name"
  log="$build_dir/fuzz/logs/$name.log"
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  local inputs=("$corpus" "$seeds_dir/$name")
  [ -d "$regressions_dir/$name" ] && inputs+=("$regressions_dir/$name")
  start=$(date +%s)
  # -timeout: one input running longer is a hang; -rss_limit_mb: a frame's memory is bounded
  # by its format, so 2 GiB means a bomb got through.
  status=0
  "$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "${inputs[@]}" >"$log" 2>&1 || status=$?
  elapsed=$(($(date +%s) - start))
  executions=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  per_second=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  coverage=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | cut -d' ' -f2)
  local found=("$artifacts"/*)
  if [ ${#found[@]} -gt 0 ] || [ "$status" -ne 0 ]; then
    summary="FOUND ${#found[@]} file(s) in $artifacts (exit $status, log $log)"
  else
    summary=none
  fi
  printf '%-26s %8s %12s %10s %8s %s\n' "$name" "$elapsed" "${executions:--}" "${per_second:--}" \
    "${coverage:--}" "$summary" >"$summaries/$name"
}

running=0
for target in "${targets[@]}"; do
  run_one "$target" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    wait -n || true
    running=$((running - 1))
  fi
done
wait

printf '%-26s %8s %12s %10s %8s %s\n' target seconds executions "execs/s" coverage found
found_any=0
for target in "${targets[@]}"; do
  name=$(basename "$target")
  if [ ! -s "$summaries/$name" ]; then
    printf '%-26s did not report (see %s)\n' "$name" "$build_dir/fuzz/logs/$name.log"
    found_any=1
    continue
  fi
  cat "$summaries/$name"
  grep -q ' FOUND ' "$summaries/$name" && found_any=1
done
exit $found_any

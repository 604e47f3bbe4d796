#!/usr/bin/env bash
# make bench: runs every benchmark program of the build.
set -euo pipefail
build_dir=${1:-build/release}
shopt -s nullglob
programs=("$build_dir"/bench/*)
if [ ${#programs[@]} -eq 0 ]; then
  echo "no benchmark programs in $build_dir/bench yet"
  exit 0
fi
for program in "${programs[@]}"; do
  echo "== $program"
  "$program" --benchmark_counters_tabular=true
done

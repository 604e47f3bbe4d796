#!/usr/bin/env bash
# Configures one preset (default: release) and builds it, or the build preset given second (a
# build preset of the same configure preset, e.g. `fuzz fuzz-targets`). Used by make and by the
# Dockerfile.
# ccache (when installed) gets the repository root as its base directory, so that objects are
# shared between checkouts of the repository at different paths (another clone, a worktree, CI's
# fresh clone) instead of being keyed on the absolute path; the build folders' paths below it
# are the same in each.
set -euo pipefail
preset=${1:-release}
build_preset=${2:-$preset}
jobs=${JOBS:-$(nproc)}
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$PWD}
# The fuzz preset's line tables name the compiling folder; sharing an object across checkouts
# only changes which checkout a crash report's paths point into.
export CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-true}
if [ ! -f "build/$preset/build.ninja" ]; then
  cmake --preset "$preset"
fi
cmake --build --preset "$build_preset" --parallel "$jobs"

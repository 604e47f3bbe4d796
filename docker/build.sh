#!/usr/bin/env bash
# Configures and builds one preset (default: release). Used by make and by the Dockerfile.
set -euo pipefail
preset=${1:-release}
jobs=${JOBS:-$(nproc)}
cd "$(dirname "$0")/.."
if [ ! -f "build/$preset/build.ninja" ]; then
  cmake --preset "$preset"
fi
cmake --build --preset "$preset" --parallel "$jobs"

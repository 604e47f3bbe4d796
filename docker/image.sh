#!/usr/bin/env bash
# make image: builds the runtime image (rivet/rivetd:dev) and the test image (rivet/rivet-test:dev)
# from docker/Dockerfile, the names docker/compose.yaml uses, with Docker or podman
# (docker/engine.sh), after making the base images debian:12 and debian:12-slim from Debian's
# mirror when the engine lacks them (docker/base-images.sh). The builder stage runs the unit tests;
# its compiler cache outlives the images (the Dockerfile's cache mount), so that a rebuild after a
# change compiles only what changed. Builds use the host's network: apt-get in them reaches the
# Debian mirror as the host does. Full logs: build/image/*.log.
set -euo pipefail
source "$(dirname "$0")/engine.sh"
cd "$root"
started=$(date +%s)
logs=build/image
mkdir -p "$logs"

docker/base-images.sh "$engine"

build() {
  local target=$1 tag=$2 log="$logs/build-$1.log" step_started
  step_started=$(date +%s)
  echo "image: building target $target as $tag (log $log)"
  local arguments=(build --network host -f docker/Dockerfile --target "$target" -t "$tag")
  [ "$engine" = podman ] && arguments+=(--pull=never)
  if ! "$engine" "${arguments[@]}" . >"$log" 2>&1; then
    tail -40 "$log" >&2
    echo "image: building $target failed (log $log)" >&2
    exit 1
  fi
  echo "image: $tag built in $(($(date +%s) - step_started)) s"
}
build runtime rivet/rivetd:dev
build test rivet/rivet-test:dev

for tag in debian:12 debian:12-slim rivet/rivetd:dev rivet/rivet-test:dev; do
  printf 'image: %-22s %5d MB\n' "$tag" "$(($("$engine" image inspect --format '{{.Size}}' "$tag") / 1000000))"
done
echo "image: done in $(($(date +%s) - started)) s ($engine)"

#!/usr/bin/env bash
# Installs the Debian packages of a package list that are missing: docker/packages.txt (build,
# tests, tools) by default, or the list given, e.g. docker/runtime-packages.txt (what rivetd and
# rivetctl need to run). The host set-up (make deps, hence make test / make demo, hence CI) and
# the Dockerfile's stages both run this one script.
#   install-deps.sh [--check] [--clean] [LIST]
#   --check  install nothing: name the missing packages and exit 1 if there are any
#   --clean  after installing, drop apt's package lists and cache (for a small image)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
check=0
clean=0
list="$here/packages.txt"
for argument in "$@"; do
  case "$argument" in
    --check) check=1 ;;
    --clean) clean=1 ;;
    -*) echo "install-deps: unknown option '$argument'; usage: install-deps.sh [--check] [--clean] [LIST]" >&2; exit 2 ;;
    *) list=$argument ;;
  esac
done
if [ ! -f "$list" ]; then
  echo "install-deps: package list '$list' does not exist" >&2
  exit 2
fi
mapfile -t wanted < <(grep -v '^\s*#' "$list" | sed 's/\s*#.*//' | grep -v '^\s*$')
missing=()
for package in "${wanted[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi
if [ "$check" -eq 1 ]; then
  echo "install-deps: ${#missing[@]} package(s) of $list not installed: ${missing[*]}" >&2
  exit 1
fi
echo "install-deps: installing ${#missing[@]} Debian package(s): ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: not root; run as root or install them: apt-get install ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
if [ "$clean" -eq 1 ]; then
  apt-get clean
  rm -rf /var/lib/apt/lists/*
fi

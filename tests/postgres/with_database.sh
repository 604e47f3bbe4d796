#!/usr/bin/env bash
# Runs a command against a fresh database on the ctest fixture's throw-away PostgreSQL
# (test_server.sh), dropped afterwards: each argument's "{uri}" becomes the database's libpq URI.
#   with_database.sh STATE_DIR COMMAND [ARGS...]
# Exits 77 (ctest's SKIP_RETURN_CODE: skipped, saying why) where the fixture has no server.
set -euo pipefail
state=${1:?usage: with_database.sh STATE_DIR COMMAND [ARGS...]}
shift
if [ ! -s "$state/uri" ]; then
  cat "$state/skip" 2>/dev/null || echo "no PostgreSQL: the ctest fixture 'postgres' did not run"
  exit 77
fi
server=$(cat "$state/uri")
name="rivet_cmd_$$"
psql "$server" -qc "CREATE DATABASE $name"
trap 'psql "$server" -qc "DROP DATABASE IF EXISTS $name WITH (FORCE)" >/dev/null || true' EXIT
uri=${server/@\/postgres/@\/$name}
args=()
for arg in "$@"; do args+=("${arg//\{uri\}/$uri}"); done
"${args[@]}"

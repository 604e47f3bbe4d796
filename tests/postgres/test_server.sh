#!/usr/bin/env bash
# A throw-away PostgreSQL for the tests: the ctest fixture "postgres" (storage/CMakeLists.txt)
# runs `start STATE` before the tests that need it and `stop STATE` after them, even when they fail.
#   start: initdb into a fresh temporary folder (trust authentication, no fsync), then pg_ctl start
#          listening on a Unix socket in that folder only (no TCP), and writes STATE/uri, the libpq
#          URI of its "postgres" database. Where the server binaries are missing, writes STATE/skip
#          saying so instead (the tests then skip with that message) and succeeds.
#   stop:  pg_ctl stop and remove the folder.
# As root the server runs as the postgres user (it refuses to run as root), in a folder it owns.
# RIVET_PG_DURABLE=1 keeps fsync on (the benchmarks' server; tests need no durability).
set -euo pipefail
action=${1:?usage: test_server.sh start|stop STATE_DIR}
state=${2:?usage: test_server.sh start|stop STATE_DIR}

bindir=${RIVET_PG_BINDIR:-}
if [ -z "$bindir" ]; then
  bindir=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)
fi
if [ "$(id -u)" = 0 ]; then
  as_server=(runuser -u postgres --)
  user=postgres
else
  as_server=()
  user=$(id -un)
fi

case "$action" in
  start)
    rm -rf "$state"
    mkdir -p "$state"
    if [ -z "$bindir" ] || [ ! -x "$bindir/initdb" ] || [ ! -x "$bindir/pg_ctl" ]; then
      echo "PostgreSQL server binaries not found (initdb and pg_ctl in /usr/lib/postgresql/*/bin):" \
        "install the postgresql package (docker/packages.txt) or set RIVET_PG_BINDIR" | tee "$state/skip"
      exit 0
    fi
    if [ "$(id -u)" = 0 ] && ! id postgres >/dev/null 2>&1; then
      echo "running as root, and there is no postgres user to run the server as" >&2
      exit 1
    fi
    dir=$(mktemp -d /tmp/rivet-pg.XXXXXX)
    echo "$dir" >"$state/dir"
    [ "$(id -u)" = 0 ] && chown postgres: "$dir"
    "${as_server[@]}" "$bindir/initdb" -D "$dir/data" -A trust --no-sync -U "$user" >"$dir/initdb.log" 2>&1 ||
      { cat "$dir/initdb.log" >&2; exit 1; }
    options="-k $dir -c listen_addresses=''"
    [ "${RIVET_PG_DURABLE:-0}" = 1 ] || options="$options -F"
    "${as_server[@]}" "$bindir/pg_ctl" -D "$dir/data" -l "$dir/server.log" -o "$options" -w start >/dev/null ||
      { cat "$dir/server.log" >&2; exit 1; }
    echo "postgresql://$user@/postgres?host=$dir" >"$state/uri"
    echo "PostgreSQL $("$bindir/postgres" --version | awk '{print $3}') at $(cat "$state/uri")"
    ;;
  stop)
    if [ -f "$state/dir" ]; then
      dir=$(cat "$state/dir")
      "${as_server[@]}" "$bindir/pg_ctl" -D "$dir/data" -m fast -w stop >/dev/null || true
      rm -rf "$dir"
    fi
    rm -rf "$state"
    ;;
  *)
    echo "unknown action '$action': start or stop" >&2
    exit 2
    ;;
esac

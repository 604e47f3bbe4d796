# Sourced by docker/image.sh and docker/image-test.sh: chooses the container engine and sets it up.
# Docker when its daemon answers; otherwise podman (daemonless, installed with the other tools of
# docker/image-packages.txt), set up through its own containers.conf so that nothing under /etc
# changes. RIVET_ENGINE=docker|podman forces one. Sets `engine` and `compose` (a command array).
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
if [ -z "${RIVET_ENGINE:-}" ]; then
  if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
    RIVET_ENGINE=docker
  else
    RIVET_ENGINE=podman
  fi
fi
engine=$RIVET_ENGINE
"$root/docker/install-deps.sh" "$root/docker/image-packages.txt"
case "$engine" in
  docker)
    compose=(docker compose)
    ;;
  podman)
    compose=(podman-compose)
    # podman's containers.conf, read instead of the system's (CONTAINERS_CONF), under build/
    # (ignored by git and by the build context). The limits are the host's: podman's defaults
    # (1048576 open files, as many processes) are above the hard limits of some hosts, where every
    # container then fails ("setrlimit RLIMIT_NOFILE: Operation not permitted"); processes at
    # most 32768, the most podman 4.3's conmon hands on (measured: 32769 is refused).
    conf_dir="$root/build/podman"
    mkdir -p "$conf_dir"
    nofile=$(ulimit -Hn)
    nproc=$(ulimit -Hu)
    [ "$nofile" = unlimited ] || [ "$nofile" -gt 1048576 ] && nofile=1048576
    [ "$nproc" = unlimited ] || [ "$nproc" -gt 32768 ] && nproc=32768
    cat >"$conf_dir/containers.conf" <<CONF
# Written by docker/engine.sh; podman reads it through CONTAINERS_CONF.
[containers]
default_ulimits = ["nofile=$nofile:$nofile", "nproc=$nproc:$nproc"]
# What Debian's /usr/share/containers/containers.conf sets, kept since that file is now skipped.
default_sysctls = ["net.ipv4.ping_group_range=0 0"]

[engine]
# runc rather than crun: crun refuses hosts whose cgroups are a v1/v2 hybrid ("cgroups in hybrid
# mode not supported"); runc runs on hybrid, v1 and v2 hosts alike.
runtime = "runc"
CONF
    export CONTAINERS_CONF="$conf_dir/containers.conf"
    ;;
  *)
    echo "engine: RIVET_ENGINE must be docker or podman, not '$engine'" >&2
    exit 2
    ;;
esac

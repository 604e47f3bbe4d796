#!/usr/bin/env bash
# Makes the base images docker/Dockerfile starts from, debian:12 and debian:12-slim, from Debian's
# mirror, for machines that reach a Debian mirror but no image registry. Each is made only when
# the engine lacks it, the way Debian's official images are made (debuerreotype, the tool and the
# steps of its examples/debian.sh): a minbase debootstrap of bookworm, the minimizing config
# (policy-rc.d, no apt caches, no translations, gzipped indexes), bookworm-updates and security
# applied; then `slim` is a copy with debuerreotype-slimify's dpkg path excludes (documentation
# except copyright files, man pages, info, translations except locale.alias), applied to what is
# installed and kept for what apt installs later. The tarballs drop apt's lists and caches.
#   base-images.sh ENGINE        ENGINE: podman or docker
# RIVET_DEBIAN_MIRROR, RIVET_DEBIAN_SECURITY_MIRROR: the mirrors (default: the ones apt uses here,
# else deb.debian.org); the images' apt sources name them too, so their apt-get reaches them.
set -euo pipefail
engine=${1:?usage: base-images.sh podman|docker}
suite=bookworm

have() { "$engine" image inspect "$1" >/dev/null 2>&1; }
if have debian:12 && have debian:12-slim; then
  exit 0
fi

# The first URIs of the host's deb822 sources for the main and the security archive.
host_uri() {
  local pattern=$1
  grep -h '^URIs:' /etc/apt/sources.list.d/*.sources 2>/dev/null | awk '{print $2}' | grep -E "$pattern" | head -1
}
mirror=${RIVET_DEBIAN_MIRROR:-$(host_uri '/debian/?$')}
mirror=${mirror:-http://deb.debian.org/debian}
security=${RIVET_DEBIAN_SECURITY_MIRROR:-$(host_uri '/debian-security/?$')}
security=${security:-http://deb.debian.org/debian-security}

work=$(mktemp -d /var/tmp/rivet-base.XXXXXX)
trap 'rm -rf "$work"' EXIT
rootfs=$work/rootfs
started=$(date +%s)
echo "base-images: debootstrap --variant=minbase $suite from $mirror (a few minutes)"
debuerreotype-init --non-debian "$rootfs" "$suite" "$mirror" >"$work/init.log" 2>&1 || {
  tail -20 "$work/init.log" >&2
  exit 1
}
# The sources official bookworm images carry (deb822), on the mirrors chosen above.
rm -f "$rootfs/etc/apt/sources.list"
cat >"$rootfs/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $mirror
Suites: $suite $suite-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: $security
Suites: $suite-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
debuerreotype-minimizing-config "$rootfs"
debuerreotype-apt-get "$rootfs" update -qq
debuerreotype-apt-get "$rootfs" full-upgrade -yqq >/dev/null
mkdir "$rootfs-slim"
tar -cC "$rootfs" . | tar -xC "$rootfs-slim"
debuerreotype-slimify "$rootfs-slim"

import() {
  local tree=$1 tag=$2
  # machine-id left out as the official images do: the container never booted.
  debuerreotype-tar --exclude ./etc/machine-id "$tree" "$work/$tag.tar"
  if [ "$engine" = docker ]; then
    docker import --change 'CMD ["bash"]' "$work/$tag.tar" "debian:$tag" >/dev/null
  else
    podman import --quiet --change 'CMD ["bash"]' "$work/$tag.tar" "debian:$tag" >/dev/null
  fi
  printf 'base-images: debian:%-8s %4d MB\n' "$tag" \
    "$(($("$engine" image inspect --format '{{.Size}}' "debian:$tag") / 1000000))"
}
import "$rootfs" 12
import "$rootfs-slim" 12-slim
echo "base-images: made in $(($(date +%s) - started)) s"

#!/usr/bin/env bash
# The README's two commands on a fresh Debian 13 system: a minimal Debian 13
# (trixie) made with debootstrap in DIR, a clone of this checkout's HEAD in it,
# and there, as root, `./setup.sh && .venv/bin/polyshade render` and
# `./setup.sh && .venv/bin/python -m pytest`, each from nothing but what
# setup.sh installs (Debian 13's Python 3.13, Mesa 25, glslang, validation
# layer, and the project's packages from PyPI):
#
#     bash bench/debian13_chroot.sh DIR        # as root, on a Debian machine
#
# bench/debian13_lavapipe.sh runs this checkout's own virtual environment on
# Debian 13's drivers; this runs setup.sh itself there, on Debian 13's
# interpreter. Only the kernel is the host's. The host's own certificate
# authorities (/usr/local/share/ca-certificates) and its pip and proxy
# settings from the environment are passed in, so that a machine whose
# registries are reached through a proxy reaches them from inside too.
# Writes DIR/setup.log and DIR/pytest.log; exits with pytest's status.
set -euo pipefail
if [ $# -ne 1 ]; then echo "usage: bash bench/debian13_chroot.sh DIR" >&2; exit 2; fi
if [ "$(id -u)" -ne 0 ]; then echo "debian13_chroot.sh: must run as root (debootstrap, chroot)" >&2; exit 2; fi
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$1"
dir=$(cd "$1" && pwd)
if [ -e "$dir/root/polyshade" ]; then
    echo "debian13_chroot.sh: $dir/root/polyshade exists: give an empty or new DIR" >&2; exit 2
fi
command -v debootstrap > /dev/null || DEBIAN_FRONTEND=noninteractive apt-get install -y -qq debootstrap > /dev/null
if [ ! -x "$dir/usr/bin/apt-get" ]; then
    debootstrap --variant=minbase --include=ca-certificates trixie "$dir" http://deb.debian.org/debian > "$dir.debootstrap.log"
fi
if compgen -G "/usr/local/share/ca-certificates/*" > /dev/null; then
    mkdir -p "$dir/usr/local/share/ca-certificates"
    cp /usr/local/share/ca-certificates/* "$dir/usr/local/share/ca-certificates/"
    chroot "$dir" update-ca-certificates > /dev/null 2>&1
fi
cp /etc/resolv.conf "$dir/etc/resolv.conf"
git clone -q "$root" "$dir/root/polyshade"
mounts=()
cleanup() { for ((i = ${#mounts[@]} - 1; i >= 0; i--)); do umount -l "${mounts[i]}" 2> /dev/null || true; done; }
trap cleanup EXIT
mount -t proc proc "$dir/proc" && mounts+=("$dir/proc")
mount --rbind /sys "$dir/sys" && mounts+=("$dir/sys")
mount --rbind /dev "$dir/dev" && mounts+=("$dir/dev")
# a clean environment, but for the proxy and pip settings a registry may need
pass=(HOME=/root LANG=C.UTF-8 PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin)
for v in $(env | grep -oE '^(https?_proxy|HTTPS?_PROXY|no_proxy|NO_PROXY|PIP_[A-Z_]+)=' | tr -d '='); do
    [ "$v" = PIP_FIND_LINKS ] && continue  # a folder of the host's
    pass+=("$v=${!v}")
done
run() { chroot "$dir" /usr/bin/env -i "${pass[@]}" bash -c "cd /root/polyshade && $1"; }
start=$(date +%s)
run "./setup.sh && .venv/bin/polyshade render --force -o demo.png" > "$dir/setup.log" 2>&1
echo "debian13_chroot.sh: setup and demo render done in $(( $(date +%s) - start )) s ($dir/setup.log)"
run ".venv/bin/python -c 'import sys; print(sys.version.split()[0])'; \
     dpkg-query -W -f='\${Package} \${Version}\n' mesa-vulkan-drivers glslang-tools vulkan-validationlayers"
start=$(date +%s)
status=0
run "./setup.sh && .venv/bin/python -m pytest -p no:cacheprovider -q" > "$dir/pytest.log" 2>&1 || status=$?
tail -n 3 "$dir/pytest.log"
echo "debian13_chroot.sh: the test command exited with $status after $(( $(date +%s) - start )) s ($dir/pytest.log)"
exit $status

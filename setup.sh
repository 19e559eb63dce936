#!/usr/bin/env bash
# Sets polyshade up on a fresh Debian 12 or 13 machine, as root: the Debian
# packages (Vulkan loader, Mesa lavapipe, glslang, the Khronos validation
# layer, Python), a virtual environment in .venv, and the project installed
# into it with its test extras. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")"
# libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri: OpenGL on llvmpipe through EGL, the peer of `polyshade bench`
packages=(python3 python3-venv python3-pip mesa-vulkan-drivers libvulkan1 glslang-tools vulkan-validationlayers
          chromium chromium-driver  # chromium: the serve page's browser tests
          libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri)
missing=()
for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    export DEBIAN_FRONTEND=noninteractive DEBCONF_NOWARNINGS=yes
    echo "setup.sh: installing ${missing[*]}"
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${missing[@]}" > /dev/null
fi
# Debian's interpreter, not whatever python3 comes first on PATH
if [ ! -x .venv/bin/python ]; then
    /usr/bin/python3 -m venv .venv
fi
# -qq: errors only (a machine's own pip configuration may warn about folders it lacks)
.venv/bin/python -m pip install -qq --upgrade pip
.venv/bin/python -m pip install -qq -e '.[test]'

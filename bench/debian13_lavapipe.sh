#!/usr/bin/env bash
# Debian 13's lavapipe (Mesa 25), its Vulkan loader and validation layer, its
# OpenGL on llvmpipe through EGL (the peer of polyshade bench), its
# glslangValidator and its C library, unpacked into one folder on a Debian 12 machine, with a
# Python wrapper that runs this checkout's virtual environment on them:
#
#     bash bench/debian13_lavapipe.sh DIR
#     DIR/python -m pytest                 # the test suite on Mesa 25
#     DIR/python bench/mesa_versions.py    # (or any script) on Mesa 25
#
# Nothing is installed: the packages are downloaded from Debian's archive
# with apt's state kept inside DIR and unpacked with dpkg -x. The wrapper
# starts the system's python3.11 under Debian 13's dynamic loader and C
# library (newer than Debian 12's, which Mesa 25 needs), points the Vulkan
# loader at DIR's lavapipe and validation layer, and adds this checkout's
# .venv to the module path. It sets sys.executable to itself, so that
# subprocesses (the command-line tests, bench scripts) run the same way.
set -euo pipefail
if [ $# -ne 1 ]; then echo "usage: bash bench/debian13_lavapipe.sh DIR" >&2; exit 2; fi
root=$(cd "$(dirname "$0")/.." && pwd)
mkdir -p "$1"
dir=$(cd "$1" && pwd)
if [ ! -d "$root/.venv" ]; then echo "debian13_lavapipe.sh: no .venv in $root: run ./setup.sh first" >&2; exit 2; fi
mkdir -p "$dir"/apt/{lists/partial,cache/archives/partial} "$dir/debs" "$dir/root" "$dir/icd" "$dir/layers" "$dir/bin"
echo "deb [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://deb.debian.org/debian trixie main" \
    > "$dir/apt/sources.list"
touch "$dir/apt/status"
apt_opts=(-o "Dir::Etc::sourcelist=$dir/apt/sources.list" -o Dir::Etc::sourceparts=/dev/null
          -o "Dir::State::Lists=$dir/apt/lists" -o "Dir::Cache=$dir/apt/cache" -o "Dir::State::status=$dir/apt/status"
          -o APT::Sandbox::User=root)
apt-get -qq "${apt_opts[@]}" update
# the packages and everything they depend on (virtual packages left out)
mapfile -t pkgs < <(apt-cache "${apt_opts[@]}" depends --recurse --no-recommends --no-suggests --no-conflicts \
    --no-breaks --no-replaces --no-enhances mesa-vulkan-drivers libvulkan1 vulkan-validationlayers libc6 \
    libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri glslang-tools | grep -v '^[ <]' | sort -u)
(cd "$dir/debs" && apt-get -qq "${apt_opts[@]}" download "${pkgs[@]}")
for d in "$dir"/debs/*.deb; do dpkg -x "$d" "$dir/root"; done
lib="$dir/root/usr/lib/x86_64-linux-gnu"
sed "s|\"libvulkan_lvp.so\"|\"$lib/libvulkan_lvp.so\"|" "$dir/root/usr/share/vulkan/icd.d/lvp_icd.json" > "$dir/icd/lvp.json"
sed "s|\"libVkLayer_khronos_validation.so\"|\"$lib/libVkLayer_khronos_validation.so\"|" \
    "$dir/root/usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json" \
    > "$dir/layers/VkLayer_khronos_validation.json"
cat > "$dir/bin/glslangValidator" <<EOF
#!/usr/bin/env bash
exec $lib/ld-linux-x86-64.so.2 --library-path $lib $dir/root/usr/bin/glslangValidator "\$@"
EOF
chmod +x "$dir/bin/glslangValidator"
site=$(ls -d "$root"/.venv/lib/python3*/site-packages)
py=$(readlink -f "$root/.venv/bin/python")
cat > "$dir/python" <<EOF
#!/usr/bin/env bash
# $py with this checkout's .venv, on Debian 13's C library and lavapipe (made by bench/debian13_lavapipe.sh)
# set once: a subprocess keeps what its parent set, or changed (a test naming a missing driver)
if [ -z "\${POLYSHADE_DEBIAN13:-}" ]; then
    export POLYSHADE_DEBIAN13=1 VK_DRIVER_FILES=$dir/icd/lvp.json VK_ICD_FILENAMES=$dir/icd/lvp.json \\
        VK_LAYER_PATH=$dir/layers __EGL_VENDOR_LIBRARY_FILENAMES=$dir/root/usr/share/glvnd/egl_vendor.d/50_mesa.json \\
        LIBGL_DRIVERS_PATH=$lib/dri GBM_BACKENDS_PATH=$lib/gbm PATH=$dir/bin:\$PATH
fi
exec $lib/ld-linux-x86-64.so.2 --library-path $lib "$py" -c '
import os, runpy, site, sys
site.addsitedir("$site")
sys.executable = "$dir/python"
args = sys.argv[1:]
while args and args[0].startswith("-") and args[0] not in ("-m", "-c"):  # interpreter flags
    if args[0] in ("-W", "-X"):
        if args[0] == "-W":
            sys.warnoptions.append(args[1])
            import warnings
            warnings._processoptions([args[1]])
        args = args[2:]
    else:  # -B, -s, -E, -u, -I, ...: no effect here
        args = args[1:]
if not args:
    raise SystemExit("python wrapper: give a script, -m module or -c code")
if args[0] == "-m":
    sys.argv = args[1:]
    sys.path.insert(0, os.getcwd())
    runpy.run_module(sys.argv[0], run_name="__main__", alter_sys=True)
elif args[0] == "-c":
    sys.argv = ["-c"] + args[2:]
    sys.path.insert(0, "")
    exec(compile(args[1], "<string>", "exec"), {"__name__": "__main__"})
else:
    sys.argv = args
    sys.path.insert(0, os.path.dirname(os.path.abspath(args[0])))
    runpy.run_path(args[0], run_name="__main__")
' "\$@"
EOF
chmod +x "$dir/python"
"$dir/python" -m polyshade devices

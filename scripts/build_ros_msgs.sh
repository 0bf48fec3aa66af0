#!/usr/bin/env bash
# Builds the suite's interface package msgs/hsr_handover_msgs with the real rosidl generators
# of the ROS 2 wheels in VENV (default .venv-ros) and installs it into
# VENV/ws/hsr_handover_msgs, so rclpy can decode /handover/plan and call /handover/execute.
# Rebuilds only when the package's files changed. Needs gcc/g++ and Python.h (CPython's
# include directory); cmake and ninja come from PyPI (tests/python/requirements-ros-build.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${1:-.venv-ros}
venv=$(cd "$venv" && pwd)
pkg=msgs/hsr_handover_msgs
prefix=$venv/ws/hsr_handover_msgs
stamp=$prefix/.built-from
want=$(cat "$pkg"/package.xml "$pkg"/CMakeLists.txt "$pkg"/msg/*.msg "$pkg"/action/*.action | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    exit 0
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/python/requirements-ros-build.txt
# The wheels' generator_py CMake exports carry their build machine's Python paths
# (/opt/python/cp311-cp311/...): point them at this interpreter's.
pyinc=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['include'])")
npinc=$("$venv/bin/python" -c "import numpy; print(numpy.get_include())")
if [ ! -f "$pyinc/Python.h" ]; then
    echo "build_ros_msgs.sh: $pyinc/Python.h missing (install the python3-dev package)" >&2
    exit 1
fi
{ grep -rlZ /opt/python/cp311-cp311 "$venv/share" --include='*.cmake' || true; } | xargs -0 -r sed -i \
    -e "s#/opt/python/cp311-cp311/include/python3.11#$pyinc#g" \
    -e "s#/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include#$npinc#g"
build=$(mktemp -d)
trap 'rm -rf "$build"' EXIT
export PATH="$venv/bin:$PATH" AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
cmake -S "$pkg" -B "$build" -G Ninja -DCMAKE_INSTALL_PREFIX="$prefix" \
    -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF >"$build/configure.log" 2>&1 \
    || { cat "$build/configure.log" >&2; exit 1; }
cmake --build "$build" >"$build/build.log" 2>&1 || { tail -50 "$build/build.log" >&2; exit 1; }
rm -rf "$prefix"
cmake --install "$build" >/dev/null
echo "$want" >"$stamp"
echo "built $pkg with rosidl into $prefix"

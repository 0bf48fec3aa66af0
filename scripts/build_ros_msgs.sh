#!/usr/bin/env bash
# Builds the suite's interface packages with the real rosidl generators of the ROS 2 wheels in
# VENV (default .venv-ros) and installs them into VENV/ws/hsr_handover_msgs:
# msgs/hsr_handover_msgs, so rclpy can decode /handover/plan and call /handover/execute, and
# tests/ros_pkgs/hri_msgs (ROS4HRI's IdsList and BodyPosture) and tests/ros_pkgs/tf2_msgs
# (TFMessage only), so an rclpy peer can stand in for a REP 155 body detector and its TF
# frames: PyPI has no wheel of either package (tests/ros_pkgs/README.md).
# Rebuilds only when the packages' files changed. Needs gcc/g++ and Python.h (CPython's
# include directory); cmake and ninja come from PyPI (tests/python/requirements-ros-build.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${1:-.venv-ros}
venv=$(cd "$venv" && pwd)
pkgs="tests/ros_pkgs/tf2_msgs tests/ros_pkgs/hri_msgs msgs/hsr_handover_msgs"
prefix=$venv/ws/hsr_handover_msgs
stamp=$prefix/.built-from
want=$(for pkg in $pkgs; do cat "$pkg"/package.xml "$pkg"/CMakeLists.txt "$pkg"/msg/*.msg; done \
    | cat - msgs/hsr_handover_msgs/action/*.action | sha256sum | cut -d' ' -f1)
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
rm -rf "$prefix"
for pkg in $pkgs; do
    b=$build/$(basename "$pkg")
    cmake -S "$pkg" -B "$b" -G Ninja -DCMAKE_INSTALL_PREFIX="$prefix" \
        -DPython3_EXECUTABLE="$venv/bin/python" -DBUILD_TESTING=OFF >"$b.configure.log" 2>&1 \
        || { cat "$b.configure.log" >&2; exit 1; }
    cmake --build "$b" >"$b.build.log" 2>&1 || { tail -50 "$b.build.log" >&2; exit 1; }
    cmake --install "$b" >/dev/null
done
echo "$want" >"$stamp"
echo "built $pkgs with rosidl into $prefix"

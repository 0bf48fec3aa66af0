#!/usr/bin/env bash
# Installs the suite into PREFIX, laid out as an ament package prefix, so the binaries find
# their defaults without the source tree and `ros2 run` / `ros2 launch` find the package:
#   PREFIX/lib/hsr_handover/   context_estimator handover_policy dmp_executor fake_hsr handover
#   PREFIX/bin/                links to them
#   PREFIX/share/hsr_handover/ params/ (node params, models, training config), urdf/, bags/,
#                              launch/handover.launch.xml, package.xml
#   PREFIX/share/ament_index/resource_index/packages/hsr_handover
# Then: export AMENT_PREFIX_PATH=PREFIX:$AMENT_PREFIX_PATH PATH=PREFIX/bin:$PATH
#
# Usage: scripts/install.sh [--no-build] PREFIX [cargo build options]
#   e.g. scripts/install.sh /opt/hsr_handover --no-default-features --features humble
#   --no-build installs the binaries already in ${CARGO_TARGET_DIR:-target}/release.
set -euo pipefail
build=1
if [ "${1:-}" = "--no-build" ]; then build=0; shift; fi
prefix=${1:?usage: scripts/install.sh [--no-build] PREFIX [cargo build options]}
shift
cd "$(dirname "$0")/.."
repo=$PWD
bins="context_estimator handover_policy dmp_executor fake_hsr handover"
if [ "$build" = 1 ]; then
    cargo build --release -p hsr_handover_nodes --bins "$@"
fi
target=${CARGO_TARGET_DIR:-$repo/target}/release
mkdir -p "$prefix"
prefix=$(cd "$prefix" && pwd)
lib=$prefix/lib/hsr_handover
share=$prefix/share/hsr_handover
mkdir -p "$lib" "$prefix/bin" "$share" "$prefix/share/ament_index/resource_index/packages"
for b in $bins; do
    install -m 755 "$target/$b" "$lib/$b"
    ln -sf "../lib/hsr_handover/$b" "$prefix/bin/$b"
done
rm -rf "$share/params" "$share/urdf" "$share/bags" "$share/launch"
cp -r params urdf bags launch "$share/"
version=$(sed -n 's/^version *= *"\(.*\)"/\1/p' Cargo.toml | head -1)
# the package manifest colcon builds from (nodes/package.xml), with the workspace's version
sed "s#<version>.*</version>#<version>$version</version>#" nodes/package.xml > "$share/package.xml"
touch "$prefix/share/ament_index/resource_index/packages/hsr_handover"
echo "installed hsr_handover $version into $prefix"

#!/usr/bin/env bash
# README command 2: the whole test suite.
# Installs the Python cross-checkers the tests compare against (rosbags, an independent
# rosbag2/CDR implementation), then runs every Rust test (unit tests next to the code,
# integration tests over real DDS on loopback in tests/). Release profile: the demo uses the
# same build, and the DDS tests run at realistic speed.
set -euo pipefail
cd "$(dirname "$0")/.."
python3 -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
cargo test --workspace --release "$@"

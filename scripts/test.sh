#!/usr/bin/env bash
# README command 2: the whole test suite.
# Installs what the tests compare against (test-only):
#   - rosbags, an independent rosbag2/CDR implementation (tests/python/requirements.txt);
#   - rclpy of ROS 2 Jazzy with Fast DDS, a real ROS 2 peer, into .venv-ros
#     (tests/python/requirements-ros.txt; the wheels need their own venv), and the suite's
#     interface package built there by the real rosidl generators (scripts/build_ros_msgs.sh);
# it does that while cargo builds the tests, then runs every Rust test (unit tests next to the
# code, integration tests over real DDS on loopback in tests/). Release profile: the demo uses
# the same build, and the DDS tests run at realistic speed.
set -euo pipefail
cd "$(dirname "$0")/.."
# DDS Security (SROS2) links the system OpenSSL (openssl-sys), and the security test makes its
# keystore with the openssl command: Debian's libssl-dev, pkg-config and openssl.
if ! pkg-config --exists openssl 2> /dev/null || ! command -v openssl > /dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get > /dev/null; then
        apt-get install -y -q libssl-dev pkg-config openssl > /dev/null \
            || { apt-get update -q > /dev/null && apt-get install -y -q libssl-dev pkg-config openssl > /dev/null; }
    else
        echo "test.sh: needs OpenSSL's headers and tool: apt-get install libssl-dev pkg-config openssl" >&2
        exit 1
    fi
fi
venv=.venv-ros
python_setup() {
    python3 -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt
    if [ ! -x "$venv/bin/python" ]; then
        python3 -m venv "$venv"
    fi
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/python/requirements-ros.txt
    scripts/build_ros_msgs.sh "$venv"
}
# The Python set-up (42 s on a fresh machine: downloads, unpacking, the rosidl build) runs
# while cargo builds the tests; no build step needs it. Its output is shown once it is done.
cargo_args=()
for a in "$@"; do
    [ "$a" = "--" ] && break
    cargo_args+=("$a")
done
setup_log=$(mktemp)
trap 'rm -f "$setup_log"' EXIT
python_setup > "$setup_log" 2>&1 &
setup=$!
if ! cargo test --workspace --release --no-run ${cargo_args[@]+"${cargo_args[@]}"}; then
    wait "$setup" || true
    exit 1
fi
if ! wait "$setup"; then
    cat "$setup_log" >&2
    echo "test.sh: the Python set-up failed (output above)" >&2
    exit 1
fi
cat "$setup_log"
rm -f "$setup_log"
export HSR_ROS_PYTHON="$PWD/$venv/bin/python"
# Three tests at a time in each test binary (libtest's default is one per core). The DDS
# tests mostly wait on the network and the clock: at two at a time the DDS binary used 20 %
# of two cores (146 s wall, 60 s CPU). At four it took 86 s, until the start-pose demos on
# simulated time at 5x joined it: on 2026-12-22 (2-core VM, idle) two of three runs at four
# failed three timing-bound tests each (tracking errors, a stop that came late: starved
# nodes), in 101-103 s; at three it passes, in 131 s. At eight, starved nodes miss their
# deadlines every time. Each test has its own domain.
export RUST_TEST_THREADS="${RUST_TEST_THREADS:-3}"
# A DDS test binary that hangs is stopped by its watchdog (tests/support: thread stacks to
# stderr and to $HSR_HANG_REPORTS); then the suite runs once more, and must pass.
export HSR_HANG_REPORTS="${CARGO_TARGET_DIR:-$PWD/target}/hang-reports"
rm -rf "$HSR_HANG_REPORTS"
log=$(mktemp)
trap 'rm -f "$setup_log" "$log"' EXIT
set +e
cargo test --workspace --release --no-fail-fast "$@" 2>&1 | tee "$log"
status=${PIPESTATUS[0]}
set -e
if [ "$status" = 0 ]; then
    exit 0
fi
if compgen -G "$HSR_HANG_REPORTS/*.txt" > /dev/null; then
    echo "=== test.sh: a test binary hung and was stopped (its stacks: $HSR_HANG_REPORTS):" \
        "$(ls "$HSR_HANG_REPORTS")" "; running the suite once more ===" >&2
    exec cargo test --workspace --release "$@"
fi
# Some DDS tests bound timing on the fake robot (tracking errors, a stop within a tick, a
# velocity without jumps); on a loaded 2-core VM one of them fails in about one run of five
# (2026-12-22, docs/testing.md). Up to three failed tests run once more, on their own; they
# must pass then, and the flake is reported. More failures, or a failure again, fail.
mapfile -t failed < <(sed -n 's/^test \([^ ]*\) \.\.\. FAILED$/\1/p' "$log" | sort -u)
if [ "$#" = 0 ] && [ "${#failed[@]}" -ge 1 ] && [ "${#failed[@]}" -le 3 ]; then
    echo "=== test.sh: ${#failed[@]} test(s) failed: ${failed[*]}; running them once more, alone ===" >&2
    if cargo test --workspace --release --no-fail-fast -- --exact "${failed[@]}"; then
        echo "=== test.sh: FLAKY on this machine (failed under load, passed alone): ${failed[*]} ===" >&2
        exit 0
    fi
fi
exit 1

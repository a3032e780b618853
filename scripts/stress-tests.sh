#!/usr/bin/env bash
# Runs the timing-sensitive tests many times on a loaded machine, to catch the tests
# (and the product code) that only work when the scheduler is kind: the ones that talk
# to simulated devices over pseudo-terminals (hil, live, device sessions, serial and pty
# transports) and the stepcal commands that record, stream or navigate against
# `stepcal sim --pty`. Exits non-zero if any run of any of them fails.
#
#   scripts/stress-tests.sh [build dir, default build/ci]
#
# Environment:
#   STRESS_REPEAT=N    runs per test until the first failure (default 20)
#   STRESS_LOAD=N      busy-loop processes started beside the tests (default: the number
#                      of cores), killed when the script ends (also on Ctrl-C)
#   STRESS_JOBS=N      tests run at once (default: cores + 2)
#   STRESS_REGEX=RE    which tests (ctest -R; default: the list below)
#
# Build first (scripts/build.sh build/ci ...). The load is bounded: STRESS_LOAD shell
# loops at normal priority (as a compile beside the tests would be: a loop at nice 19
# hardly delays anything), each capped to 30 minutes and killed on exit.
set -euo pipefail
cd "$(dirname "$0")/.."

dir=${1:-build/ci}
repeat=${STRESS_REPEAT:-20}
cores=$(nproc)
load=${STRESS_LOAD:-$cores}
jobs=${STRESS_JOBS:-$((cores + 2))}
# Every test that waits on a device, a pty, a child process or the wall clock.
regex=${STRESS_REGEX:-'^test_(hil_.*|live_reconnect|device_.*|pty|serial_transport|byte_pipe|tee_transport|usb_transport|recording_replay|port_discovery|cli_(record|navigate|calibrate_live|stream|devices_probe|sim|demo|storage))$'}

if [ ! -f "$dir/CTestTestfile.cmake" ]; then
  echo "stress-tests.sh: no tests in $dir; build it first (scripts/build.sh $dir ...)" >&2
  exit 2
fi

pids=()
stop_load() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
}
trap stop_load EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
for _ in $(seq 1 "$load"); do
  timeout 1800 bash -c 'while :; do :; done' &
  pids+=($!)
done

echo "== $load busy loops beside ctest -j$jobs --repeat until-fail:$repeat -R '$regex' in $dir"
start=$(date +%s)
rc=0
CTEST_OUTPUT_ON_FAILURE=1 ctest --test-dir "$dir" -j"$jobs" --repeat until-fail:"$repeat" -R "$regex" || rc=$?
echo "== $(($(date +%s) - start)) s, ctest exit code $rc"
exit "$rc"

#!/usr/bin/env bash
# stepcal's main job, end to end, on simulated hardware: `stepcal demo` records a
# calibration walk through the serial driver (two simulated IMUs on pseudo-terminals),
# calibrates the user's step-length model, records a building walk that reuses it
# (hybrid), processes it in every mode and evaluates against the ground truth, printing
# every command it runs. Installs what is missing and builds the program first.
#   ./scripts/demo.sh [--user 1..4] [--dir DIR] [--seed N]
set -euo pipefail
cd "$(dirname "$0")/.."

./scripts/setup-deps.sh
# The same build folder and flags as scripts/test.sh, but only the program.
if [ ! -f build/ci/build.ninja ]; then
  cmake -S . -B build/ci -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" \
    -DSTEPCAL_WERROR=ON >/dev/null
fi
echo "building stepcal (first time: a few minutes) ..."
cmake --build build/ci --target stepcal -- -j"$(nproc)" --quiet
exec build/ci/app/stepcal demo "$@"

#!/usr/bin/env bash
# Garbage frames through the C API (tests/runtime/c_api_fuzz.c) at full length: scattered,
# huge, swapped, coincident and NaN markers, jumping and backward timestamps. ctest runs the
# same program for 10^5 frames (runtime_c_api_fuzz).
#   scripts/fuzz_runtime.sh              # 10^6 frames, seed 1
#   FRAMES=10000000 SEED=7 scripts/fuzz_runtime.sh
# Build directory: BUILD_DIR (default build, configured if needed). Exit 0 when every check
# passed (no NaN, every angle within the joint limits, documented statuses).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
BUILD=${BUILD_DIR:-$ROOT/build}
[ -f "$BUILD/CMakeCache.txt" ] || cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$BUILD" -j"${JOBS:-1}" --target test_runtime_c_fuzz ft_runtime_c_test_data
DATA=$BUILD/fuzz_runtime_data
"$BUILD/libs/runtime/ft_runtime_c_test_data" "$ROOT/../shared/data/pavllo2018" "$DATA" >/dev/null
time "$BUILD/bin/test_runtime_c_fuzz" "$DATA/reference.pt" "$DATA/session.csv" \
  "${FRAMES:-1000000}" "${SEED:-1}"

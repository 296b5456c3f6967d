#!/usr/bin/env bash
# The main job end to end on the embedded default: installs what is missing, builds,
# simulates a small dataset with the default scenario and prints its summary.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
FT=${BUILD_DIR:-build}/bin/fingertrack
OUT=${DEMO_DIR:-out/demo}
MINUTES=${DEMO_MINUTES:-3}
rm -rf "$OUT"
mkdir -p "$(dirname "$OUT")"

echo "== simulate: default scenario, ${MINUTES} training minutes"
$FT simulate --config configs/sim/default.toml --out "$OUT/dataset" --minutes "$MINUTES" --seed 1
echo
echo "== inspect: a test session"
$FT inspect "$(ls "$OUT"/dataset/*.h5 | tail -n 1)"

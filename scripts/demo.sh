#!/usr/bin/env bash
# The main job end to end on the embedded default: installs what is missing, builds, then
# simulate -> fuse -> train -> evaluate -> export -> track on a small simulated dataset.
# DEMO_MINUTES (training minutes to simulate, default 4) and DEMO_EPOCHS (default 15) size it.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
scripts/build.sh
FT=${BUILD_DIR:-build}/bin/fingertrack
OUT=${DEMO_DIR:-out/demo}
MINUTES=${DEMO_MINUTES:-4}
EPOCHS=${DEMO_EPOCHS:-15}
rm -rf "$OUT"
mkdir -p "$OUT"

echo "== simulate: default scenario, ${MINUTES} training minutes"
$FT simulate --config configs/sim/default.toml --out "$OUT/dataset" --minutes "$MINUTES" --seed 1
TEST_SESSION=$(awk -F"[\"']" '/^file/ {f=$2} /^split/ && /test/ {print f; exit}' "$OUT/dataset/manifest.toml")

echo
echo "== inspect: test session $TEST_SESSION"
$FT inspect "$OUT/dataset/$TEST_SESSION"

echo
echo "== fuse: Ceres calibration + tracking of every session (fused / glove-only / IK vs truth)"
$FT fuse "$OUT/dataset" --jobs 2

echo
echo "== train: marker and joint predictors (at most $EPOCHS epochs)"
$FT train --dataset "$OUT/dataset" --model both --out "$OUT/run" --max-epochs "$EPOCHS"

echo
echo "== evaluate: test split, paper metrics vs baselines"
$FT evaluate --model "$OUT/run" --dataset "$OUT/dataset" --out "$OUT/report"
cat "$OUT/report/report.md"

echo
echo "== export: TorchScript model file"
$FT export --run "$OUT/run" --out "$OUT/model.pt"

echo
echo "== track: replay the test session through the real-time runtime"
$FT track --model "$OUT/model.pt" --in "$OUT/dataset/$TEST_SESSION" --occlude temporal-0-3s \
  --out "$OUT/track.bvh" --h5 "$OUT/track.h5"
echo
echo "demo outputs in $OUT: dataset/, run/ (training log and curves), report/ (report.md, figures),"
echo "model.pt, track.bvh (open in Blender), track.h5"

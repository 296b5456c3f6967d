#!/usr/bin/env bash
# Builds every prior-shift benchmark set (datasets/shift-*: simulated motion outside the
# default generator's training ranges, TEST ONLY; configs/sim/README.md, "Prior-shift
# benchmark") into OUT/shift-<name>, each a dataset with a test split only. A set that is
# already built and unchanged is left as is (dataset build's own up-to-date check).
# Then, beside the in-distribution test split (the PCA baseline fits on its train split):
#   fingertrack evaluate --model RUN --dataset data/sim --shifted OUT/shift-* --out REPORT
#
# usage: scripts/build_shift_sets.sh OUT_DIR [--jobs N]
# env:   FT (fingertrack binary, default build/bin/fingertrack)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FT=${FT:-$ROOT/build/bin/fingertrack}
OUT=${1:?usage: scripts/build_shift_sets.sh OUT_DIR [--jobs N]}
shift
JOBS=2
if [[ "${1:-}" == "--jobs" ]]; then JOBS=${2:?--jobs needs a number}; fi
mkdir -p "$OUT"
for recipe in "$ROOT"/datasets/shift-*/; do
  name=$(basename "$recipe")
  echo "== $name"
  "$FT" dataset build "$recipe" --out "$OUT/$name" --jobs "$JOBS"
done
echo "prior-shift sets in $OUT:"
ls -d "$OUT"/shift-*

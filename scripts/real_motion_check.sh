#!/usr/bin/env bash
# The shared real-motion check (issue 11): recorded human finger motion, replayed into the
# default layout as a test set no synthetic-trained model has seen.
#   1. fuse the real Qualisys take (13 markers, right hand, 60 s) markers-only with its own
#      hand model -> real joint angles;
#   2. `motion import` them onto the default hand model (pavllo2018) by geometry;
#   3. `simulate` the default scenario (glove, cameras, subject S4) playing ONLY that motion
#      into a small dataset whose test split is that motion.
# Then: fingertrack evaluate --model RUN --dataset OUT/dataset --out REPORT
#
# usage: scripts/real_motion_check.sh OUT_DIR [--force]
# env:   FT (fingertrack binary, default build/bin/fingertrack), FT_SHARED_DATA_DIR,
#        TEST_MINUTES (default 3), SEED (default 11)
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
FT=${FT:-$ROOT/build/bin/fingertrack}
DATA=${FT_SHARED_DATA_DIR:-$ROOT/../shared/data}
OUT=${1:?usage: scripts/real_motion_check.sh OUT_DIR [--force]}
FORCE=${2:-}
TEST_MINUTES=${TEST_MINUTES:-3}
SEED=${SEED:-11}
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)

if [[ -n "$FORCE" ]]; then rm -rf "$OUT/fused.h5" "$OUT/fused.fusion.json" "$OUT/motion.h5" "$OUT/dataset"; fi

echo "== 1. fuse the real take (markers only)"
"$FT" fuse --markers "$DATA/qualisys-glove/recording.tsv" \
  --hand "$ROOT/configs/hand/qualisys-glove13.toml" --map "$ROOT/configs/map/qualisys-glove13.toml" \
  --subject R1 --session R1_take --out "$OUT/fused.h5" --no-compare

echo "== 2. retarget onto the default hand model"
"$FT" motion import "$OUT/fused.h5" --hand "$ROOT/configs/hand/pavllo2018.toml" --out "$OUT/motion.h5"

echo "== 3. simulate the default layout playing only that motion"
# The default scenario with absolute paths, a token train split (the simulator needs one;
# generator motion), no val, the test subject S4 playing only the motion file (as
# recorded: no time warp, no angle noise; each session from a random start).
sed -e "s|^hand_model = \"../hand/|hand_model = \"$ROOT/configs/hand/|" \
    -e "s|^gestures = \"gestures.toml\"|gestures = \"$ROOT/configs/sim/gestures.toml\"|" \
    -e "s|^seed = .*|seed = $SEED|" \
    -e "s|^train_minutes = .*|train_minutes = 0.2|" \
    -e "s|^val_minutes = .*|val_minutes = 0.0|" \
    -e "s|^test_minutes = .*|test_minutes = $TEST_MINUTES|" \
    -e "s|^session_minutes = .*|session_minutes = 1.0|" \
    "$ROOT/configs/sim/default.toml" > "$OUT/real_motion.toml"
cat >> "$OUT/real_motion.toml" <<TOML

# Added by scripts/real_motion_check.sh: the real motion is the only source of the test
# split; the token train split stays synthetic (the PCA baseline fits on it).
[[motion.sources]]
kind = "file"
path = "$OUT/motion.h5"
splits = ["test"]
TOML
"$FT" simulate --config "$OUT/real_motion.toml" --out "$OUT/dataset" --jobs 2 ${FORCE:+--force}
echo "== 4. fuse the test sessions (the joint truth of evaluate --angles fused)"
# Only the test split (subject S4): the token train sessions are 3 s of calibration pose,
# too short for the glove clock-offset estimate.
for f in "$OUT"/dataset/S4_*.h5; do "$FT" fuse "$f"; done
"$FT" inspect "$OUT/dataset"
echo "dataset: $OUT/dataset (test split: subject S4 playing the real take)"

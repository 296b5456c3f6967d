#!/usr/bin/env bash
# Damaged-file corpus check: N randomly damaged copies of a few session files, each
# described the way `fingertrack inspect` does under a time limit (tests/tools/damaged_files.cpp
# says how), every 50th also through the real command. 0 crashes, 0 hangs, 0 errors that
# are not a one-line input error, or the exit code is 1.
#
#   scripts/damaged_files.sh BUILD_DIR WORK_DIR [N] [SESSION.h5 ...]
#
# Without sessions it simulates a small dataset into WORK_DIR/sessions (the default
# scenario, 1 train minute) and damages its first, middle and last session; a fixture
# session with every group (truth, fused, pred) is always added. Environment: SEED (1),
# TIMEOUT_S (30). Prints the counts and the time taken; WORK_DIR/log.txt has every file.
set -euo pipefail
if [ $# -lt 2 ]; then
  sed -n '2,12p' "$0" >&2
  exit 2
fi
BUILD=$1
WORK=$2
N=${3:-1000}
shift $(($# < 3 ? $# : 3))
SEED=${SEED:-1}
TIMEOUT_S=${TIMEOUT_S:-30}
FT=$BUILD/bin/fingertrack
TOOL=$BUILD/tests/damaged_files

mkdir -p "$WORK"
sources=("$@")
if [ ${#sources[@]} -eq 0 ]; then
  rm -rf "$WORK/sessions"
  "$FT" -q simulate --out "$WORK/sessions" --minutes 1 --seed "$SEED" --jobs 1
  mapfile -t all < <(ls "$WORK"/sessions/*.h5)
  sources=("${all[0]}" "${all[$((${#all[@]} / 2))]}" "${all[-1]}")
fi
exec "$TOOL" --out "$WORK" --count "$N" --seed "$SEED" --timeout "$TIMEOUT_S" --fixture \
  --cli "$FT" --cli-every 50 "${sources[@]}"

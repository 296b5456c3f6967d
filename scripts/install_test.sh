#!/usr/bin/env bash
# Installs a build into a temporary prefix and runs the installed toolkit from a folder
# outside the source tree: --help, a short simulation with the installed default config,
# inspect and view on its output. The defaults shown by --help must point into the prefix.
# Then the embeddable runtime as an application uses it: the installed libfingertrack.so needs
# none of torch / c10 / HDF5 / Ceres / toml++ / BLAS (ldd); the installed C example builds
# against the prefix with find_package(fingertrack) and with pkg-config, shared and static,
# and tracks a marker table `track --csv` wrote with the same angles in every build, mapping
# no forbidden library while it runs (LD_DEBUG=libs); a plugin-style dlopen / dlclose
# unloads it (ft_load_probe, which also prints its load time and memory). README.md's
# embedding snippets build and run against the prefix (scripts/readme_snippets.sh).
#   scripts/install_test.sh BUILD_DIR
set -euo pipefail
BUILD=$(cd "$1" && pwd)
SRC=$(cd "$(dirname "$0")/.." && pwd)
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
PREFIX=$TMP/prefix
cmake --install "$BUILD" --prefix "$PREFIX" >"$TMP/install.log"
FT=$PREFIX/bin/fingertrack
DATA=$PREFIX/share/fingertrack
cd "$TMP"
unset FINGERTRACK_DATA_DIR

fail() { echo "install_test: $*" >&2; exit 1; }
# Help text goes through a here-string, not a pipe into grep -q: grep exits at the first match
# and the writer's next line then dies of SIGPIPE, which pipefail turns into a failure.
"$FT" --help >"$TMP/help.txt" || fail "fingertrack --help failed"
grep -q "simulate" "$TMP/help.txt" || fail "--help does not list the commands"
grep -qF "$DATA/configs/sim/default.toml" <<<"$("$FT" simulate --help)" || fail "simulate's default config is not in $DATA"
grep -qF "$DATA/configs/hand/pavllo2018.toml" <<<"$("$FT" export --help)" || fail "export's default hand model is not in $DATA"
if [ -d "$DATA/reference/pavllo2018" ]; then
  grep -qF "$DATA/reference/pavllo2018" <<<"$("$FT" evaluate --help)" || fail "evaluate's default --reference is not in $DATA"
fi
"$FT" -q simulate --out "$TMP/sim" --minutes 0.05 --seed 3 --jobs 1 || fail "simulate with the installed config failed"
"$FT" inspect "$TMP/sim" >"$TMP/inspect.txt" || fail "inspect of the simulated dataset failed"
grep -q "all sessions share one marker and joint layout" "$TMP/inspect.txt" || fail "inspect output unexpected"
# The viewer's page code comes from the prefix (three.js from Debian's libjs-three).
if [ -f /usr/share/javascript/three/three.min.js ]; then
  "$FT" -q view "$(ls "$TMP"/sim/*.h5 | head -1)" --out "$TMP/view.html" >/dev/null || fail "view with the installed page code failed"
  grep -q "window.fingertrackView" "$TMP/view.html" || fail "the page lacks the viewer's code"
fi

# ---- The embeddable runtime ----
FORBIDDEN='torch|c10|hdf5|ceres|tomlplusplus|blas|gomp|opencv|gdal|Qt5'
LIB=$PREFIX/lib/libfingertrack.so
[ -f "$PREFIX/lib/libfingertrack.a" ] || fail "libfingertrack.a is not installed"
[ -f "$PREFIX/lib/cmake/fingertrack/fingertrackConfig.cmake" ] || fail "no CMake package"
[ -f "$PREFIX/lib/pkgconfig/fingertrack.pc" ] || fail "no pkg-config file"
ldd "$LIB" >"$TMP/ldd.txt"
if grep -Ei "$FORBIDDEN" "$TMP/ldd.txt"; then fail "the installed libfingertrack.so needs the libraries above"; fi
grep -q "not found" "$TMP/ldd.txt" && fail "libfingertrack.so has unresolved dependencies: $(cat "$TMP/ldd.txt")"
REF=$DATA/reference/pavllo2018
if [ ! -d "$REF" ]; then
  echo "install_test: ok without the runtime checks (no reference models in $DATA/reference)"
  exit 0
fi
"$FT" -q export --from-reference "$REF" --out "$TMP/model.pt" >/dev/null || fail "export of the reference model failed"
SESSION=$(find "$TMP/sim" -name '*.h5' | sort | head -1)
[ -n "$SESSION" ] || fail "the simulated dataset has no session"
"$FT" -q track --model "$TMP/model.pt" --in "$SESSION" --occlude temporal-0-3s --csv "$TMP/markers.csv" \
  --h5 "$TMP/pred.h5" >/dev/null || fail "track --csv failed"
EX=$DATA/examples
[ -f "$EX/track_session.c" ] && [ -f "$EX/marker_csv.h" ] && [ -f "$EX/CMakeLists.txt" ] || fail "the C example is not installed"
cp -r "$EX" "$TMP/example"   # an application's own copy, outside the prefix
cd "$TMP/example"
export PKG_CONFIG_PATH=$PREFIX/lib/pkgconfig
cmake -S . -B build-shared -DCMAKE_PREFIX_PATH="$PREFIX" >"$TMP/ex.log" 2>&1 &&
  cmake --build build-shared >>"$TMP/ex.log" 2>&1 || fail "find_package build of the example failed: $(tail -5 "$TMP/ex.log")"
cmake -S . -B build-static -DCMAKE_PREFIX_PATH="$PREFIX" -DFT_EXAMPLE_STATIC=ON >>"$TMP/ex.log" 2>&1 &&
  cmake --build build-static >>"$TMP/ex.log" 2>&1 || fail "find_package static build of the example failed: $(tail -5 "$TMP/ex.log")"
# shellcheck disable=SC2046
cc -std=c99 track_session.c $(pkg-config --cflags --libs fingertrack) -Wl,-rpath,"$PREFIX/lib" -lm \
  -o pc-shared || fail "pkg-config build of the example failed"
# shellcheck disable=SC2046
cc -std=c99 track_session.c $(pkg-config --cflags --libs fingertrack-static) -Wl,--gc-sections -lm \
  -o pc-static || fail "pkg-config static build of the example failed"
for exe in build-shared/track_session build-static/track_session pc-shared pc-static; do
  LD_DEBUG=libs "./$exe" "$TMP/model.pt" "$TMP/markers.csv" >"$TMP/run.txt" 2>"$TMP/libs.txt" ||
    fail "$exe failed: $(tail -3 "$TMP/run.txt")"
  grep -q "calling init" "$TMP/libs.txt" || fail "LD_DEBUG=libs printed nothing for $exe"
  if grep "calling init" "$TMP/libs.txt" | grep -Ei "$FORBIDDEN"; then fail "$exe mapped the libraries above"; fi
  grep -Eq "^tracked [1-9][0-9]* of [0-9]+ frames" "$TMP/run.txt" || fail "$exe: unexpected output: $(tail -3 "$TMP/run.txt")"
  grep -v "^fingertrack " "$TMP/run.txt" >"$TMP/run_$(basename "$(dirname "$exe")")_$(basename "$exe").txt"
done
for f in "$TMP"/run_*.txt; do
  cmp -s "$f" "$TMP/run_build-shared_track_session.txt" || fail "the example's results differ between builds ($f)"
done
case $(grep -c libfingertrack "$TMP/libs.txt") in 0) ;; *) fail "the static example loads libfingertrack.so" ;; esac
# README.md's C and C++ embedding snippets, built and run against the prefix.
"$SRC/scripts/readme_snippets.sh" "$PREFIX" "$TMP/model.pt" || fail "README.md's embedding snippets"
PROBE=$BUILD/bin/ft_load_probe
if [ -x "$PROBE" ]; then
  "$PROBE" "$LIB" "$TMP/model.pt" torch c10 hdf5 ceres tomlplusplus blas >"$TMP/probe.txt" ||
    fail "ft_load_probe: $(cat "$TMP/probe.txt")"
  sed 's/^/install_test: /' "$TMP/probe.txt"
fi
echo "install_test: ok ($PREFIX: $(find "$PREFIX" -type f | wc -l) files; example built 4 ways: $(tail -1 "$TMP/run_build-shared_track_session.txt"))"

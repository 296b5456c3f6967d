#!/usr/bin/env bash
# Builds the C and C++ snippets of README.md's "Embedding the runtime" section against an
# install prefix (pkg-config, shared library, warnings as errors; the C++ one also with
# find_package(fingertrack) and fingertrack::runtime) and, given a model file,
# runs them: each must exit 0 and the C one print its summary line. scripts/install_test.sh
# calls it; by hand:
#   scripts/readme_snippets.sh PREFIX [MODEL.pt]
set -euo pipefail
SRC=$(cd "$(dirname "$0")/.." && pwd)
PREFIX=$(cd "$1" && pwd)
MODEL=${2:-}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fail() { echo "readme_snippets: $*" >&2; exit 1; }
# The first ```c and the first ```cpp block after the section heading.
awk -v dir="$TMP" '
  /^## Embedding the runtime/ { in_section = 1; next }
  in_section && /^## / { in_section = 0 }
  in_section && !out && /^```(c|cpp)$/ { lang = substr($0, 4); if (!(lang in seen)) { seen[lang] = 1; out = dir "/snippet." lang }; next }
  out && /^```$/ { close(out); out = ""; next }
  out { print > out }
' "$SRC/README.md"
[ -s "$TMP/snippet.c" ] || fail "README.md has no \`\`\`c block under \"## Embedding the runtime\""
[ -s "$TMP/snippet.cpp" ] || fail "README.md has no \`\`\`cpp block under \"## Embedding the runtime\""
export PKG_CONFIG_PATH=$PREFIX/lib/pkgconfig
FLAGS=$(pkg-config --cflags --libs fingertrack) || fail "pkg-config finds no fingertrack in $PREFIX"
# shellcheck disable=SC2086
cc -std=c99 -Wall -Wextra -Werror "$TMP/snippet.c" $FLAGS -Wl,-rpath,"$PREFIX/lib" -o "$TMP/app_c" \
  2>"$TMP/cc.log" || fail "the C snippet does not build: $(head -5 "$TMP/cc.log")"
# shellcheck disable=SC2086
c++ -std=c++17 -Wall -Wextra -Werror "$TMP/snippet.cpp" $FLAGS -Wl,-rpath,"$PREFIX/lib" -o "$TMP/app_cpp" \
  2>"$TMP/cxx.log" || fail "the C++ snippet does not build: $(head -5 "$TMP/cxx.log")"
# The README's CMake line: find_package + fingertrack::runtime, for the C++ snippet.
mkdir -p "$TMP/cmake"
cp "$TMP/snippet.cpp" "$TMP/cmake/app.cpp"
cat >"$TMP/cmake/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.16)
project(readme_snippet CXX)
find_package(fingertrack 0.2 REQUIRED)
add_executable(app app.cpp)
target_compile_features(app PRIVATE cxx_std_17)
target_link_libraries(app PRIVATE fingertrack::runtime)
CMAKE
cmake -S "$TMP/cmake" -B "$TMP/cmake/build" -DCMAKE_PREFIX_PATH="$PREFIX" >"$TMP/cmake.log" 2>&1 &&
  cmake --build "$TMP/cmake/build" >>"$TMP/cmake.log" 2>&1 ||
  fail "the C++ snippet does not build with find_package(fingertrack): $(tail -5 "$TMP/cmake.log")"
if [ -n "$MODEL" ]; then
  "$TMP/cmake/build/app" "$MODEL" >/dev/null 2>&1 || fail "the C++ snippet built with CMake failed on $MODEL"
  "$TMP/app_c" "$MODEL" >"$TMP/c.txt" 2>&1 || fail "the C snippet failed: $(cat "$TMP/c.txt")"
  grep -Eq "^fingertrack [0-9.]+: [1-9][0-9]* markers, [0-9]+ joints$" "$TMP/c.txt" ||
    fail "the C snippet printed: $(cat "$TMP/c.txt")"
  "$TMP/app_cpp" "$MODEL" >"$TMP/cpp.txt" 2>&1 || fail "the C++ snippet failed: $(cat "$TMP/cpp.txt")"
  "$TMP/app_c" "$TMP/no-such-model.pt" >/dev/null 2>&1 && fail "the C snippet accepted a missing model"
  "$TMP/app_cpp" "$TMP/no-such-model.pt" >/dev/null 2>&1 && fail "the C++ snippet accepted a missing model"
fi
echo "readme_snippets: ok (C and C++ built against $PREFIX (pkg-config, CMake)${MODEL:+, run on $(basename "$MODEL")}: $(cat "$TMP/c.txt" 2>/dev/null))"

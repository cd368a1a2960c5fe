#!/bin/sh
# Configures (once) and builds the libFuzzer targets with clang in their own build tree, for
# the fuzz runs of the test suite (tests/e2e/fuzz.cmake).
#   fuzz_build.sh SOURCE_DIR BUILD_DIR TARGET...
# Exit 77 (a skip) where clang cannot link -fsanitize=fuzzer (no libclang-rt).
set -eu
src=$1; bin=$2
shift 2
mkdir -p "$bin"
probe="$bin/probe.cpp"
printf '#include <cstdint>\n#include <cstddef>\nextern "C" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n' > "$probe"
if ! clang++ -fsanitize=fuzzer,address "$probe" -o "$bin/probe" 2>"$bin/probe.log"; then
  echo "skip: clang++ cannot build a libFuzzer target here: $(head -c 300 "$bin/probe.log")"
  exit 77
fi
if [ ! -f "$bin/build.ninja" ]; then
  cmake -S "$src" -B "$bin" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
    -DCAD2SG_FUZZ=ON -DCAD2SG_BUILD_TESTS=OFF -DCAD2SG_BUILD_BENCH=OFF > "$bin/configure.log" 2>&1 \
    || { cat "$bin/configure.log"; exit 1; }
fi
cmake --build "$bin" --target "$@"

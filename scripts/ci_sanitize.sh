#!/usr/bin/env bash
# Builds the sanitizer configuration in build-asan and runs the unit tests of the CPU modules
# and the e2e tests of the readers that take untrusted files under ASan + UBSan (issue 17).
# Run from the repository root after scripts/setup.sh. Any sanitizer report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
# The ASan + UBSan configuration (CAD2SG_SANITIZE=ON, issue 17) in a tree of its own:
# the unit tests of the CPU modules and the e2e tests of the readers that take untrusted
# files (hostile inputs, OBJ, glTF, STEP/IGES errors) run under the sanitizers; any report
# fails the run. Benchmarks and the GL renderer's tests are left out (the second build would
# double CI time for code the first run already covers). Time it adds: docs/hostile-input.md.
san_tests='^((GltfImporter|ObjTest|StepReferenceCheck|Part21Records|Ap242Tessellated|Aabb|AtomicFile|Scene|SceneBuilder|Check|Restructure|RestructureDegenerate|GltfWriter|TriangleStrip|Weld|Normals|Decimate)[.]|hostile_|obj_|gltf_|step_iges_bad_)'
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAD2SG_SANITIZE=ON \
  -DCAD2SG_BUILD_BENCH=OFF \
  && cmake --build build-asan --target cad2sg graph_tests importers_tests converters_tests \
  && ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:handle_segv=1 \
     UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     ctest --test-dir build-asan --output-on-failure -j2 --timeout 900 -R "$san_tests" -LE fuzz

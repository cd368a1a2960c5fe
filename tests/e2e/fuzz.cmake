# The OBJ parser under libFuzzer (-fsanitize=fuzzer,address,undefined), part of every test
# run: the first test builds the fuzzer with clang in <build>/fuzz (its own build tree; the
# main build may use g++), the second fuzzes for 60 s from importers/fuzz/corpus (new inputs
# go to a scratch corpus in the build tree). A crash fails the test and leaves the input in
# <build>/fuzz/artifacts: add it to importers/fuzz/corpus and to the OBJ unit tests.
# A build configured with CAD2SG_FUZZ=ON has its own obj_fuzz_60s test instead.
find_program(CAD2SG_CLANGXX clang++)
if(CAD2SG_CLANGXX AND NOT CAD2SG_FUZZ)
  set(_fz ${CMAKE_BINARY_DIR}/fuzz)
  add_test(NAME obj_fuzz_build
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/scripts/fuzz_build.sh ${PROJECT_SOURCE_DIR} ${_fz})
  set_tests_properties(obj_fuzz_build PROPERTIES LABELS "fuzz" TIMEOUT 900
                       SKIP_RETURN_CODE 77 FIXTURES_SETUP obj_fuzz_bin)
  file(MAKE_DIRECTORY ${_fz}/scratch_corpus ${_fz}/artifacts)
  # sh: a skipped build (no libFuzzer runtime) skips this too instead of failing it.
  add_test(NAME obj_fuzz_60s
           COMMAND sh -c "test -x \"$0\" || { echo 'skip: no fuzzer built'; exit 77; }; exec \"$0\" \"$@\""
                   ${_fz}/importers/fuzz/obj_fuzz -max_total_time=60 -max_len=4096 -timeout=10
                   -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix=${_fz}/artifacts/
                   ${_fz}/scratch_corpus ${PROJECT_SOURCE_DIR}/importers/fuzz/corpus)
  set_tests_properties(obj_fuzz_60s PROPERTIES LABELS "fuzz" TIMEOUT 240
                       SKIP_RETURN_CODE 77 FIXTURES_REQUIRED obj_fuzz_bin)
endif()

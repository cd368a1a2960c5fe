# Every parser we own under libFuzzer (-fsanitize=fuzzer,address,undefined), part of every
# test run: the first test builds the fuzzers with clang in <build>/fuzz (its own build
# tree; the main build may use g++), then each fuzzes for CAD2SG_FUZZ_SECONDS from
# importers/fuzz/corpus/<name> (tests/e2e/fuzz_runs.cmake). A crash fails its test and
# leaves the input in <build>/fuzz/artifacts: add it to the seeds and to a unit test.
# A build configured with CAD2SG_FUZZ=ON declares the same runs itself instead.
find_program(CAD2SG_CLANGXX clang++)
if(CAD2SG_CLANGXX AND NOT CAD2SG_FUZZ)
  include(${CMAKE_CURRENT_LIST_DIR}/fuzz_runs.cmake)
  set(_fz ${CMAKE_BINARY_DIR}/fuzz)
  list(TRANSFORM CAD2SG_FUZZERS APPEND _fuzz OUTPUT_VARIABLE _targets)
  add_test(NAME fuzz_build
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/scripts/fuzz_build.sh ${PROJECT_SOURCE_DIR} ${_fz}
                   ${_targets})
  set_tests_properties(fuzz_build PROPERTIES LABELS "fuzz" TIMEOUT 1500
                       SKIP_RETURN_CODE 77 FIXTURES_SETUP fuzz_bins)
  cad2sg_fuzz_runs(${_fz}/importers/fuzz ${_fz} fuzz_bins)
endif()

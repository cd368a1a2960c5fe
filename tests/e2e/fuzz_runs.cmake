# cad2sg_fuzz_runs(BIN_DIR WORK_DIR FIXTURE): a short libFuzzer run of every fuzzer in
# importers/fuzz (binaries in BIN_DIR) from its seeds in importers/fuzz/corpus/<name>/; new
# inputs go to WORK_DIR/<name>_corpus, crashes to WORK_DIR/artifacts/ (add each to the seeds
# and to a unit test). FIXTURE (may be empty) is the fixture that builds the binaries.
# Budget: the whole fuzz stage stays under ~4 minutes of CI on 2 cores (20 s a fuzzer, two
# at a time).
set(CAD2SG_FUZZERS obj mtl gltf draco part21 ap242 camera_path)
set(CAD2SG_FUZZ_SECONDS 20 CACHE STRING "Seconds of each fuzzer's run in the test suite")
function(cad2sg_fuzz_runs bin work fixture)
  file(MAKE_DIRECTORY ${work}/artifacts)
  # A real AP242 tessellated file as an extra seed, copied into the build tree only.
  set(_tet ${CAD2SG_CORPUS_DIR}/step/tessellated_tetrahedron_ap242.step)
  if(EXISTS ${_tet})
    file(COPY ${_tet} DESTINATION ${work}/ap242_corpus)
  endif()
  foreach(f ${CAD2SG_FUZZERS})
    file(MAKE_DIRECTORY ${work}/${f}_corpus)
    set(_max_len 4096)
    if(f STREQUAL "part21" OR f STREQUAL "ap242" OR f STREQUAL "gltf")
      set(_max_len 16384)
    endif()
    # sh: a skipped build (no libFuzzer runtime) skips the run too instead of failing it.
    add_test(NAME ${f}_fuzz_run
             COMMAND sh -c "test -x \"$0\" || { echo 'skip: no fuzzer built'; exit 77; }; exec \"$0\" \"$@\""
                     ${bin}/${f}_fuzz -max_total_time=${CAD2SG_FUZZ_SECONDS} -max_len=${_max_len}
                     -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
                     -artifact_prefix=${work}/artifacts/${f}-
                     ${work}/${f}_corpus ${PROJECT_SOURCE_DIR}/importers/fuzz/corpus/${f})
    set_tests_properties(${f}_fuzz_run PROPERTIES LABELS "fuzz" TIMEOUT 240 SKIP_RETURN_CODE 77
      ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/importers/fuzz/lsan.supp")
    if(fixture)
      set_tests_properties(${f}_fuzz_run PROPERTIES FIXTURES_REQUIRED ${fixture})
    endif()
  endforeach()
endfunction()

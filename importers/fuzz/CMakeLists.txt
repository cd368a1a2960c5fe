# libFuzzer entry points (CAD2SG_FUZZ=ON). The parser sources are compiled into the fuzzer
# itself so that they carry the coverage instrumentation; the rest links as usual.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "CAD2SG_FUZZ needs clang: configure with -DCMAKE_C_COMPILER=clang "
                      "-DCMAKE_CXX_COMPILER=clang++")
endif()

set(_obj_src ${CMAKE_CURRENT_SOURCE_DIR}/../src)
add_executable(obj_fuzz obj_fuzz.cpp ${_obj_src}/obj_parser.cpp ${_obj_src}/obj_mesh.cpp
  ${_obj_src}/obj_mtl.cpp)
target_include_directories(obj_fuzz PRIVATE ${_obj_src} ${CMAKE_CURRENT_SOURCE_DIR}/../include)
target_link_libraries(obj_fuzz PRIVATE cad2sg::graph FastFloat::fast_float Threads::Threads)
target_compile_options(obj_fuzz PRIVATE ${CAD2SG_WARNINGS} -g -fno-omit-frame-pointer
  -fsanitize=fuzzer,address,undefined)
target_link_options(obj_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)

# A short fuzz run is part of the suite when fuzzing is enabled: about a minute from the
# seed corpus (new inputs go to a scratch corpus in the build tree, never the source tree).
if(CAD2SG_BUILD_TESTS)
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/obj_corpus)
  file(MAKE_DIRECTORY ${_work})
  add_test(NAME obj_fuzz_60s
    COMMAND obj_fuzz -max_total_time=60 -max_len=4096 -timeout=10 -rss_limit_mb=2048
            -print_final_stats=1 ${_work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
  set_tests_properties(obj_fuzz_60s PROPERTIES LABELS "fuzz" TIMEOUT 180)
endif()

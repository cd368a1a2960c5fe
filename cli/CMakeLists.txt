# The cad2sg executable: one file per command (cmd_*.cpp), each registering itself.
# Everything but the batch worker is compiled once into an object library; the worker is
# compiled twice: into cad2sg, and with CAD2SG_TEST_HOOKS (its fault injection for the batch
# tests) into cad2sg_test_hooks, which only the test suite runs.
file(GLOB _cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM _cli_srcs ${CMAKE_CURRENT_SOURCE_DIR}/batch_worker.cpp)
add_library(cad2sg_cli_core OBJECT ${_cli_srcs})
target_link_libraries(cad2sg_cli_core PUBLIC cad2sg::graph cad2sg::importers cad2sg::converters
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
foreach(m samples render)
  if(TARGET cad2sg::${m})
    target_link_libraries(cad2sg_cli_core PUBLIC cad2sg::${m})
    target_compile_definitions(cad2sg_cli_core PUBLIC CAD2SG_HAVE_$<UPPER_CASE:${m}>=1)
  endif()
endforeach()
cad2sg_target_defaults(cad2sg_cli_core)
# --version and the glTF asset.generator carry the project's version (project(VERSION)).
target_compile_definitions(cad2sg_cli_core PRIVATE CAD2SG_VERSION="${PROJECT_VERSION}")

add_executable(cad2sg batch_worker.cpp)
target_link_libraries(cad2sg PRIVATE cad2sg_cli_core)
cad2sg_target_defaults(cad2sg)

if(CAD2SG_BUILD_TESTS)
  add_executable(cad2sg_test_hooks batch_worker.cpp)
  target_link_libraries(cad2sg_test_hooks PRIVATE cad2sg_cli_core)
  target_compile_definitions(cad2sg_test_hooks PRIVATE CAD2SG_TEST_HOOKS=1)
  cad2sg_target_defaults(cad2sg_test_hooks)
endif()

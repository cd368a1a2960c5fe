# The cad2sg executable: one file per command (cmd_*.cpp), each registering itself.
file(GLOB _cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(cad2sg ${_cli_srcs})
target_link_libraries(cad2sg PRIVATE cad2sg::graph cad2sg::importers cad2sg::converters
  CLI11::CLI11 nlohmann_json::nlohmann_json spdlog::spdlog Threads::Threads)
foreach(m samples render)
  if(TARGET cad2sg::${m})
    target_link_libraries(cad2sg PRIVATE cad2sg::${m})
    target_compile_definitions(cad2sg PRIVATE CAD2SG_HAVE_$<UPPER_CASE:${m}>=1)
  endif()
endforeach()
# --version and the glTF asset.generator carry the project's version (project(VERSION)).
target_compile_definitions(cad2sg PRIVATE CAD2SG_VERSION="${PROJECT_VERSION}")
cad2sg_target_defaults(cad2sg)

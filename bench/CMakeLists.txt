# Benchmarks: separate executables that print tables; never tests. Each bench/*.cpp is one
# executable named after its file, linked against every cad2sg module that exists.
file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${_bench_srcs})
  get_filename_component(n ${src} NAME_WE)
  add_executable(${n} ${src})
  target_link_libraries(${n} PRIVATE cad2sg::graph cad2sg::importers cad2sg::converters
    benchmark::benchmark nlohmann_json::nlohmann_json)
  foreach(m samples render)
    if(TARGET cad2sg::${m})
      target_link_libraries(${n} PRIVATE cad2sg::${m})
    endif()
  endforeach()
  cad2sg_target_defaults(${n})
endforeach()
# obj_import_bench compares against Assimp and tinyobjloader (baselines only, never in cad2sg).
if(TARGET obj_import_bench)
  find_package(assimp REQUIRED)
  target_link_libraries(obj_import_bench PRIVATE assimp::assimp tinyobjloader::tinyobjloader)
endif()

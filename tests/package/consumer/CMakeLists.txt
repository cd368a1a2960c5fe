# A project outside cad2sg that uses the installed package, as an integrator's would:
#   cmake -S tests/package/consumer -B b -DCMAKE_PREFIX_PATH=<prefix> && cmake --build b
# It links all five targets so that every one's dependencies must be found again.
cmake_minimum_required(VERSION 3.25)
project(cad2sg_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(cad2sg 0.1 REQUIRED COMPONENTS graph importers converters samples render)
add_executable(count_parts count_parts.cpp)
target_link_libraries(count_parts PRIVATE cad2sg::importers cad2sg::converters cad2sg::samples
                                          cad2sg::render)

# Every installed header compiles in a consumer (one translation unit including them all): none
# may include a header that is not installed (a module's src/) or a private dependency's.
get_filename_component(_cad2sg_prefix "${cad2sg_DIR}/../../.." ABSOLUTE)
file(GLOB_RECURSE _cad2sg_headers RELATIVE ${_cad2sg_prefix}/include ${_cad2sg_prefix}/include/cad2sg/*.h)
list(LENGTH _cad2sg_headers _n)
if(_n LESS 10)
  message(FATAL_ERROR "only ${_n} headers installed under ${_cad2sg_prefix}/include")
endif()
set(_all "")
foreach(h ${_cad2sg_headers})
  string(APPEND _all "#include \"${h}\"\n")
endforeach()
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp CONTENT "${_all}")
target_sources(count_parts PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/all_headers.cpp)

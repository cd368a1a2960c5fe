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

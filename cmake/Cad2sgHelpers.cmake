# Shared compile settings and the per-module helpers.
set(CAD2SG_WARNINGS -Wall -Wextra)

function(cad2sg_target_defaults target)
  target_compile_options(${target} PRIVATE ${CAD2SG_WARNINGS})
  if(CAD2SG_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# cad2sg_module(NAME [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# A library from <module>/src/*.cpp with public headers in <module>/include, exported as
# cad2sg::NAME. Sources are globbed so that adding a file needs no edit here.
function(cad2sg_module name)
  cmake_parse_arguments(M "" "" "PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(cad2sg_${name} STATIC ${srcs})
  add_library(cad2sg::${name} ALIAS cad2sg_${name})
  # The source include folder only in the build tree; installed headers live in <prefix>/include
  # (cmake/Install.cmake), so the exported package names no build or source path.
  target_include_directories(cad2sg_${name}
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
    PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(cad2sg_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  # Static archives compiled position-independent, so that they link into the Python extension
  # (python/) and into a consumer's shared library; exported as cad2sg::NAME (cmake/Install.cmake).
  set_target_properties(cad2sg_${name} PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY CAD2SG_MODULES ${name})
  cad2sg_target_defaults(cad2sg_${name})
endfunction()

# cad2sg_module_tests(NAME DEPS ...): one gtest executable from <module>/tests/*.cpp.
function(cad2sg_module_tests name)
  if(NOT CAD2SG_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "" "" "DEPS;LABELS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(${name}_tests ${srcs})
  target_link_libraries(${name}_tests PRIVATE ${T_DEPS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name}_tests PRIVATE
    CAD2SG_CORPUS_DIR="${CAD2SG_CORPUS_DIR}" CAD2SG_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  cad2sg_target_defaults(${name}_tests)
  # A list cannot pass through gtest_discover_tests' PROPERTIES (it is split again in the
  # generated script): "unit" there, the module name as the directory's label.
  gtest_discover_tests(${name}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  set_property(DIRECTORY APPEND PROPERTY LABELS ${name})
endfunction()

# The shared corpus of real CAD files, read in place (never copied into the repository).
set(CAD2SG_CORPUS_DIR "${PROJECT_SOURCE_DIR}/../shared/corpus" CACHE PATH "Real CAD test files")

# cad2sg_install_data(FILE SUBDIR): run-time data of the tool (a sample, a plotting script,
# shaders), installed to <prefix>/share/cad2sg/SUBDIR and mirrored in the build tree at
# <build>/share/cad2sg/SUBDIR, so that one rule finds it from build/cli/cad2sg, from
# <prefix>/bin/cad2sg and from the Python module: the nearest ancestor of the binary's folder
# holding share/cad2sg (cad2sg::data_dir(), graph/data_dir.h). Never a path fixed at build time.
function(cad2sg_install_data file subdir)
  get_filename_component(_name ${file} NAME)
  configure_file(${file} ${PROJECT_BINARY_DIR}/share/cad2sg/${subdir}/${_name} COPYONLY)
  install(FILES ${file} DESTINATION share/cad2sg/${subdir} COMPONENT runtime)
endfunction()

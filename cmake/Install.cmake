# Install rules, the exported CMake package `cad2sg` and the Debian packages (CPack DEB).
#
# Layout under the prefix (nothing of the build or source tree is written into an installed
# file, so the prefix may be moved; tests/package checks both):
#   bin/cad2sg                               the tool                        (component runtime)
#   share/cad2sg/...                         its run-time data, found relative to the binary
#                                            (graph/data_dir.h)              (component runtime)
#   include/cad2sg/<module>/*.h              public headers                  (component dev)
#   lib/libcad2sg_<module>.a                 the module libraries            (component dev)
#   lib/cmake/cad2sg/                        cad2sgConfig.cmake, version, targets (component dev)
#   lib/python3/dist-packages/cad2sg*.so     the Python module, python/      (component python)
#
# The module libraries are static archives (PIC). Why not shared: the project is at 0.x with no
# ABI promise, so versioned sonames would only pretend; a static build gives one self-contained
# executable whose Debian dependencies are exactly the system libraries it uses (what
# dpkg-shlibdeps derives), and a Python module that needs no RPATH to find siblings. The cost:
# a consumer links the archives' private dependencies itself; the exported targets carry them
# as $<LINK_ONLY:...> and cad2sgConfig.cmake finds them again with find_dependency.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(CAD2SG_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/cad2sg CACHE STRING
    "Where cad2sgConfig.cmake goes, relative to the prefix")

# Run-time data (the bundled sample; other areas add theirs with cad2sg_install_data, see
# cmake/Cad2sgHelpers.cmake): installed to share/cad2sg and mirrored at <build>/share/cad2sg.
cad2sg_install_data(${PROJECT_SOURCE_DIR}/samples/data/gearbox.step samples)
# `cad2sg study`'s plots (cli/study_report.cpp runs it with python3-matplotlib).
cad2sg_install_data(${PROJECT_SOURCE_DIR}/scripts/study_plots.py scripts)

# The module libraries and the project-internal targets they link (cad2sg_occt,
# cad2sg_gltf_draco, ...), collected from the link graph so that a helper target another
# area adds is exported too instead of failing the export. Iterative worklist.
get_property(_cad2sg_modules GLOBAL PROPERTY CAD2SG_MODULES)
set(_cad2sg_export_targets)
set(_todo)
foreach(m ${_cad2sg_modules})
  list(APPEND _todo cad2sg_${m})
endforeach()
while(_todo)
  list(POP_FRONT _todo _t)
  if(NOT TARGET ${_t})
    continue()
  endif()
  get_target_property(_aliased ${_t} ALIASED_TARGET)
  if(_aliased)
    set(_t ${_aliased})
  endif()
  get_target_property(_imported ${_t} IMPORTED)
  if(_imported OR _t IN_LIST _cad2sg_export_targets)
    continue()
  endif()
  list(APPEND _cad2sg_export_targets ${_t})
  get_target_property(_type ${_t} TYPE)
  set(_deps)
  foreach(_prop LINK_LIBRARIES INTERFACE_LINK_LIBRARIES)
    if(_prop STREQUAL "LINK_LIBRARIES" AND _type STREQUAL "INTERFACE_LIBRARY")
      continue()
    endif()
    get_target_property(_l ${_t} ${_prop})
    if(_l)
      list(APPEND _deps ${_l})
    endif()
  endforeach()
  foreach(_d ${_deps})
    if(NOT _d MATCHES "\\$<" AND TARGET ${_d})
      list(APPEND _todo ${_d})
    endif()
  endforeach()
endwhile()
foreach(_t ${_cad2sg_export_targets})
  get_target_property(_en ${_t} EXPORT_NAME)
  if(NOT _en)
    # Not a module: exported under a name that says it is an implementation detail.
    string(REGEX REPLACE "^cad2sg_" "" _short ${_t})
    set_target_properties(${_t} PROPERTIES EXPORT_NAME internal_${_short})
  endif()
endforeach()

install(TARGETS ${_cad2sg_export_targets} EXPORT cad2sgTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
foreach(m ${_cad2sg_modules})
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${m}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
          COMPONENT dev FILES_MATCHING PATTERN "*.h" PATTERN "*.hpp")
endforeach()
install(EXPORT cad2sgTargets NAMESPACE cad2sg:: DESTINATION ${CAD2SG_INSTALL_CMAKEDIR}
        FILE cad2sgTargets.cmake COMPONENT dev)

install(TARGETS cad2sg RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)

# Which optional modules the package has: the config file checks the requested components.
set(CAD2SG_PACKAGE_MODULES ${_cad2sg_modules})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/cad2sgConfig.cmake.in
  ${PROJECT_BINARY_DIR}/cad2sgConfig.cmake INSTALL_DESTINATION ${CAD2SG_INSTALL_CMAKEDIR})
# 0.x: a minor version may break the API, so only the same major.minor is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/cad2sgConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/cad2sgConfig.cmake ${PROJECT_BINARY_DIR}/cad2sgConfigVersion.cmake
        DESTINATION ${CAD2SG_INSTALL_CMAKEDIR} COMPONENT dev)

# ---- Debian packages: `cmake --build build --target package` (or `cpack` in build/) ----------
# Three packages from one install: cad2sg (the tool and its data: what a compute node needs),
# python3-cad2sg (the Python module) and cad2sg-dev (headers, archives, CMake package).
# Runtime Depends are derived by dpkg-shlibdeps from the ELF files (package dpkg-dev).
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME cad2sg)
set(CPACK_PACKAGE_VENDOR "cad2sg")
set(CPACK_PACKAGE_CONTACT "cad2sg maintainers <cad2sg@localhost>")
# No CPACK_PACKAGE_DESCRIPTION_SUMMARY: CPackDeb would put it before every package's own
# synopsis; each CPACK_DEBIAN_<COMPONENT>_DESCRIPTION starts with its synopsis line.
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_PACKAGE_DIRECTORY ${PROJECT_BINARY_DIR}/packages)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
if(CAD2SG_PYTHON_MODULE)
  list(APPEND CPACK_COMPONENTS_ALL python)
endif()
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_HOMEPAGE "https://example.invalid/cad2sg")

set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME cad2sg)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_SECTION science)
# libepoxy opens libEGL and libGL with dlopen (headless rendering), which dpkg-shlibdeps cannot
# see; Mesa's llvmpipe driver (libgl1-mesa-dri) is what renders on a node without a GPU.
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "libegl1, libgl1")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "libgl1-mesa-dri")
set(CPACK_DEBIAN_RUNTIME_DESCRIPTION
    "CAD assemblies into render-ready scene graphs\ncad2sg reads STEP, IGES, OBJ and glTF assemblies, writes glTF 2.0 with one node per part\ninstance, restructures scene graphs and renders headless (EGL) to study occlusion culling.")

set(CPACK_DEBIAN_PYTHON_PACKAGE_NAME python3-cad2sg)
set(CPACK_DEBIAN_PYTHON_PACKAGE_SECTION python)
# The extension is built for one CPython minor version (its file name says which).
set(CPACK_DEBIAN_PYTHON_PACKAGE_DEPENDS
    "python3 (>= ${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}~), python3 (<< ${Python3_VERSION_MAJOR}.${CAD2SG_PYTHON_NEXT_MINOR}), cad2sg (= ${PROJECT_VERSION})")
set(CPACK_DEBIAN_PYTHON_DESCRIPTION
    "Python bindings of cad2sg\nimport_file() into a Scene with stats(), nodes, bounds and per-level counts;\nrestructure, glTF output and headless culling benchmarks from Python.")

set(CPACK_DEBIAN_DEV_PACKAGE_NAME cad2sg-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
# Static archives: no ELF dependency to derive. The -dev packages whose CMake packages
# cad2sgConfig.cmake finds again (the same list as cmake/Dependencies.cmake without the build
# tools); tests/package builds a consumer with exactly these.
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "cad2sg (= ${PROJECT_VERSION}), cmake (>= 3.25), pkg-config, libglm-dev, libspdlog-dev, libfmt-dev, nlohmann-json3-dev, libocct-data-exchange-dev, libocct-modeling-data-dev, libocct-modeling-algorithms-dev, libocct-ocaf-dev, libocct-visualization-dev, libocct-foundation-dev, libtbb-dev, libopenmesh-dev, libdraco-dev, libeigen3-dev, libtinygltf-dev, libstb-dev, libtinyobjloader-dev, libfast-float-dev, libepoxy-dev, libegl-dev, libglfw3-dev")
set(CPACK_DEBIAN_DEV_DESCRIPTION
    "cad2sg libraries and headers for C++ projects\nfind_package(cad2sg) gives cad2sg::graph, importers, converters, samples and render\n(static archives; the Depends are the -dev packages of their dependencies).")
include(CPack)

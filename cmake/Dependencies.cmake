# Every dependency is a Debian 12 package installed by scripts/setup.sh.
# See ../shared/docs/DEPENDENCIES.md for the traps handled here.
find_package(PkgConfig REQUIRED)
find_package(glm REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

find_package(OpenCASCADE REQUIRED COMPONENTS FoundationClasses ModelingData ModelingAlgorithms
             Visualization ApplicationFramework DataExchange)
if(NOT OpenCASCADE_VERSION VERSION_GREATER_EQUAL 7.6)
  message(FATAL_ERROR "cad2sg needs OpenCASCADE >= 7.6 (found ${OpenCASCADE_VERSION}); run scripts/setup.sh")
endif()
# OCCT's targets carry no include directory (DEPENDENCIES.md): add it as SYSTEM.
add_library(cad2sg_occt INTERFACE)
target_include_directories(cad2sg_occt SYSTEM INTERFACE /usr/include/opencascade)
target_link_libraries(cad2sg_occt INTERFACE TKernel TKMath TKG2d TKG3d TKGeomBase TKBRep TKGeomAlgo
  TKTopAlgo TKPrim TKBO TKShHealing TKMesh TKLCAF TKCAF TKXCAF TKXSBase TKSTEP TKSTEPBase
  TKSTEPAttr TKSTEP209 TKIGES TKXDESTEP TKXDEIGES TKService TKV3d TKVCAF TKBool TKFillet TKOffset)

find_package(OpenMesh REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(draco REQUIRED)
find_package(TinyGLTF REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
find_package(tinyobjloader REQUIRED)
find_package(FastFloat REQUIRED)

# tinygltf (and stb) must precede draco on the link line: libdraco.so exports its own
# tinygltf 2.6.3 and stb, which would otherwise win symbol resolution (DEPENDENCIES.md trap 2).
add_library(cad2sg_gltf_draco INTERFACE)
target_link_libraries(cad2sg_gltf_draco INTERFACE TinyGLTF::TinyGLTF ${STB_LINK_LIBRARIES}
  PkgConfig::STB draco::draco Eigen3::Eigen)

pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
find_package(glfw3 REQUIRED)

if(CAD2SG_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(CAD2SG_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# The sample generator builds parametric OpenCASCADE solids and writes STEP through XDE.
file(GLOB _samples_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_samples_srcs)
  cad2sg_module(samples PUBLIC_DEPS cad2sg::graph PRIVATE_DEPS cad2sg_occt nlohmann_json::nlohmann_json Threads::Threads)
  cad2sg_module_tests(samples DEPS cad2sg::samples cad2sg::importers)
endif()

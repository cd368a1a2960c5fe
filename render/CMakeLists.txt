# OpenGL, EGL and GLFW stay private to this module (STYLE.md rule 2).
file(GLOB _render_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_render_srcs)
  cad2sg_module(render PUBLIC_DEPS cad2sg::graph
    PRIVATE_DEPS PkgConfig::EPOXY PkgConfig::EGL glfw PkgConfig::STB nlohmann_json::nlohmann_json
                 Threads::Threads)
  cad2sg_module_tests(render DEPS cad2sg::render cad2sg::importers)
endif()

# OpenGL, EGL and GLFW stay private to this module (STYLE.md rule 2).
file(GLOB _render_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_render_srcs)
  cad2sg_module(render PUBLIC_DEPS cad2sg::graph
    PRIVATE_DEPS PkgConfig::EPOXY PkgConfig::EGL glfw PkgConfig::STB nlohmann_json::nlohmann_json
                 Threads::Threads)
  # Dear ImGui (libimgui-dev: a static, position-independent libimgui.a with the GLFW and
  # OpenGL 3 backends; it needs stb_truetype / stb_rect_pack from libstb) for the viewer's
  # panel. Optional: without it the viewer shows its counters in the title bar only. Linked
  # by path so that the installed package needs no extra pkg-config module.
  pkg_check_modules(IMGUI QUIET imgui)
  if(IMGUI_FOUND)
    find_library(CAD2SG_IMGUI_LIBRARY NAMES libimgui.a imgui HINTS ${IMGUI_LIBRARY_DIRS})
  endif()
  if(IMGUI_FOUND AND CAD2SG_IMGUI_LIBRARY)
    target_include_directories(cad2sg_render PRIVATE ${IMGUI_INCLUDE_DIRS})
    target_compile_definitions(cad2sg_render PRIVATE CAD2SG_HAVE_IMGUI=1)
    target_link_libraries(cad2sg_render PRIVATE ${CAD2SG_IMGUI_LIBRARY} PkgConfig::STB ${CMAKE_DL_LIBS})
    message(STATUS "cad2sg view: Dear ImGui panel (${CAD2SG_IMGUI_LIBRARY})")
  else()
    message(STATUS "cad2sg view: libimgui-dev not found, no panel (counters in the title bar)")
  endif()
  cad2sg_module_tests(render DEPS cad2sg::render cad2sg::importers)
endif()

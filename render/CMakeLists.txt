# OpenGL, EGL and GLFW stay private to this module (STYLE.md rule 2).
file(GLOB _render_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(_render_srcs)
  # Dear ImGui (libimgui-dev: a static, position-independent libimgui.a with the GLFW and
  # OpenGL 3 backends; imgui_draw.o needs stb_truetype / stb_rect_pack from libstb, so libimgui.a
  # must precede libstb on the link line) for the viewer's panel. Optional: without it the
  # viewer shows its counters in the title bar only. Linked by path so that the installed
  # package needs no extra pkg-config module.
  pkg_check_modules(IMGUI QUIET imgui)
  set(_render_imgui "")
  if(IMGUI_FOUND)
    find_library(CAD2SG_IMGUI_LIBRARY NAMES libimgui.a imgui HINTS ${IMGUI_LIBRARY_DIRS})
    if(CAD2SG_IMGUI_LIBRARY)
      set(_render_imgui ${CAD2SG_IMGUI_LIBRARY})
      message(STATUS "cad2sg view: Dear ImGui panel (${CAD2SG_IMGUI_LIBRARY})")
    endif()
  endif()
  if(NOT _render_imgui)
    message(STATUS "cad2sg view: libimgui-dev not found, no panel (counters in the title bar)")
  endif()
  cad2sg_module(render PUBLIC_DEPS cad2sg::graph
    PRIVATE_DEPS PkgConfig::EPOXY PkgConfig::EGL glfw ${_render_imgui} PkgConfig::STB nlohmann_json::nlohmann_json
                 Threads::Threads ${CMAKE_DL_LIBS})
  if(_render_imgui)
    target_include_directories(cad2sg_render PRIVATE ${IMGUI_INCLUDE_DIRS})
    target_compile_definitions(cad2sg_render PRIVATE CAD2SG_HAVE_IMGUI=1)
  endif()
  cad2sg_module_tests(render DEPS cad2sg::render cad2sg::importers)
endif()

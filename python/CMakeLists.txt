# The Python module `cad2sg` (pybind11, Debian pybind11-dev): one extension file,
# build/python/cad2sg.cpython-3XY-<arch>.so, installed to <prefix>/${CAD2SG_PYTHON_INSTALL_DIR}.
# It links the static module libraries (PIC), so it needs no RPATH; their symbols are kept
# out of its dynamic symbol table (--exclude-libs) so that they cannot clash with another
# extension's. NO_EXTRAS: no LTO (the archives are not LTO objects; it only slows the link).
pybind11_add_module(cad2sg_python MODULE NO_EXTRAS cad2sg_module.cpp)
set_target_properties(cad2sg_python PROPERTIES OUTPUT_NAME cad2sg
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(cad2sg_python PRIVATE cad2sg::graph cad2sg::importers cad2sg::converters)
foreach(m samples render)
  if(TARGET cad2sg::${m})
    target_link_libraries(cad2sg_python PRIVATE cad2sg::${m})
    target_compile_definitions(cad2sg_python PRIVATE CAD2SG_HAVE_$<UPPER_CASE:${m}>=1)
  endif()
endforeach()
target_compile_definitions(cad2sg_python PRIVATE CAD2SG_VERSION="${PROJECT_VERSION}")
target_link_options(cad2sg_python PRIVATE -Wl,--exclude-libs,ALL)
cad2sg_target_defaults(cad2sg_python)
install(TARGETS cad2sg_python LIBRARY DESTINATION ${CAD2SG_PYTHON_INSTALL_DIR} COMPONENT python)

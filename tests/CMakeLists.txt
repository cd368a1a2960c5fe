# End-to-end tests: each area declares its tests in tests/e2e/<area>.cmake (run the real
# cad2sg on ../shared/corpus and generated samples). Scripts live in tests/scripts/.
set(CAD2SG_E2E_OUT ${CMAKE_BINARY_DIR}/e2e-out)
file(MAKE_DIRECTORY ${CAD2SG_E2E_OUT})
set(CAD2SG_GLTF_VALIDATOR ${PROJECT_SOURCE_DIR}/tests/scripts/validate_gltf.mjs)
find_program(PYTHON3 python3 REQUIRED)
file(GLOB _e2e CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.cmake)
foreach(f ${_e2e})
  include(${f})
endforeach()

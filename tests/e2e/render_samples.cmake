# The renderer on generated samples: conservative culling (vfc, vfc+backface) is pixel-exact
# against --cull none on orbit and zoom paths, and the boombox (parts inside a case) has a
# depth complexity above 2. Variables: CAD2SG_E2E_OUT, PYTHON3.
if(NOT TARGET cad2sg::render OR NOT TARGET cad2sg::samples)
  return()
endif()
set(_rs_out ${CAD2SG_E2E_OUT}/render_samples)
set(_rs_py ${PROJECT_SOURCE_DIR}/tests/scripts/render_samples_check.py)

foreach(_s boombox city hardcases)
  add_test(NAME render_samples_gen_${_s}
           COMMAND ${PYTHON3} ${_rs_py} gen $<TARGET_FILE:cad2sg> ${_s} 0.2 ${_rs_out}/${_s}.step)
  set_tests_properties(render_samples_gen_${_s} PROPERTIES LABELS "e2e;render;samples" TIMEOUT 120
                       FIXTURES_SETUP render_samples_${_s})
  # The occlusion techniques (issue 12): pixel-identical to --cull none, nothing the oracle
  # sees missed, on the orbit and on the zoom (into the middle: views from inside boxes and
  # boxes across the near plane).
  foreach(_p orbit zoom)
    add_test(NAME render_samples_${_s}_occlusion_${_p}
             COMMAND ${PYTHON3} ${_rs_py} occlusion $<TARGET_FILE:cad2sg> ${_rs_out}/${_s}.step
                     ${_rs_out}/${_s} ${_p} 10 160x120 $<IF:$<STREQUAL:${_s},hardcases>,no,yes>)
    set_tests_properties(render_samples_${_s}_occlusion_${_p} PROPERTIES LABELS "e2e;render;samples" TIMEOUT 300
                         FIXTURES_REQUIRED render_samples_${_s})
  endforeach()
  if(_s STREQUAL "hardcases")
    continue()
  endif()
  foreach(_p orbit zoom)
    add_test(NAME render_samples_${_s}_${_p}
             COMMAND ${PYTHON3} ${_rs_py} bench $<TARGET_FILE:cad2sg> ${_rs_out}/${_s}.step
                     ${_rs_out}/${_s} ${_p} 20 320x240)
    set_tests_properties(render_samples_${_s}_${_p} PROPERTIES LABELS "e2e;render;samples" TIMEOUT 240
                         FIXTURES_REQUIRED render_samples_${_s})
  endforeach()
endforeach()

add_test(NAME render_samples_boombox_depth
         COMMAND ${PYTHON3} ${_rs_py} depth $<TARGET_FILE:cad2sg> ${_rs_out}/boombox.step
                 ${_rs_out}/boombox_depth 2)
set_tests_properties(render_samples_boombox_depth PROPERTIES LABELS "e2e;render;samples" TIMEOUT 240
                     FIXTURES_REQUIRED render_samples_boombox)

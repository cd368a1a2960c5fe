# `cad2sg bench` and `cad2sg view` end-to-end (headless EGL; the viewer under xvfb-run).
# Variables: CAD2SG_E2E_OUT, CAD2SG_CORPUS_DIR, PYTHON3.
if(NOT TARGET cad2sg::render)
  return()
endif()
set(_render_out ${CAD2SG_E2E_OUT}/render)
set(_render_py ${PROJECT_SOURCE_DIR}/tests/scripts/render_check.py)

function(cad2sg_render_test name)
  add_test(NAME render_${name} COMMAND ${PYTHON3} ${_render_py} ${ARGN})
  set_tests_properties(render_${name} PROPERTIES LABELS "e2e;render" SKIP_RETURN_CODE 77 TIMEOUT 240)
endfunction()

cad2sg_render_test(bench_parts_orbit bench $<TARGET_FILE:cad2sg> synthetic:parts:300 ${_render_out}/parts
                   --path orbit --frames 8 --size 160x120 --cull none --cull vfc --cull backface
                   --cull vfc,backface --cull vfc,contribution:16)
cad2sg_render_test(bench_city_walk bench $<TARGET_FILE:cad2sg> synthetic:city:4 ${_render_out}/city
                   --path walk --frames 8 --size 160x120 --cull vfc,backface --cull vfc)
cad2sg_render_test(bench_tree_zoom bench $<TARGET_FILE:cad2sg> synthetic:tree:5000 ${_render_out}/tree
                   --path zoom --frames 6 --size 128x96 --cull vfc)
cad2sg_render_test(images images $<TARGET_FILE:cad2sg> ${_render_out})
cad2sg_render_test(keyframe_path path $<TARGET_FILE:cad2sg> ${_render_out}/path)
cad2sg_render_test(obj_file obj $<TARGET_FILE:cad2sg> ${_render_out}/obj)
cad2sg_render_test(errors errors $<TARGET_FILE:cad2sg> ${_render_out}/errors)
cad2sg_render_test(view_xvfb view $<TARGET_FILE:cad2sg>)

# A real STEP assembly once the STEP importer reads it.
set(_as1 ${CAD2SG_CORPUS_DIR}/step/as1-oc-214-mat.stp)
if(EXISTS ${_as1})
  cad2sg_render_test(bench_step_as1 bench $<TARGET_FILE:cad2sg> ${_as1} ${_render_out}/as1
                     --path orbit --frames 6 --size 160x120 --cull none --cull vfc,backface --up z)
  # The occlusion techniques on a real assembly (conservative: 0 differing pixels).
  cad2sg_render_test(bench_step_as1_occlusion bench $<TARGET_FILE:cad2sg> ${_as1} ${_render_out}/as1_occlusion
                     --path zoom --frames 6 --size 160x120 --cull vfc,oq --cull vfc,odt --cull vfc,zread
                     --cull vfc,stencil --cull oracle --cull vfc,chc++ --cull vfc,hiz --up z)
endif()

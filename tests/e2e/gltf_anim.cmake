# glTF animations (issue 15, "Moving scenes"): `convert` writes f1anim's .anim.json into its glb,
# the Khronos validator accepts it, `bench` on the glb plays its own animation exactly as on the
# STEP file with its .anim.json (nodes updated and pixels, frame by frame), `view` plays it.
# Uses moving.cmake's f1anim (fixture moving_f1anim). Variables: CAD2SG_E2E_OUT, PYTHON3.
if(NOT TARGET cad2sg::render OR NOT TARGET cad2sg::samples)
  return()
endif()
set(_ga_out ${CAD2SG_E2E_OUT}/gltf_anim)
set(_ga_py ${PROJECT_SOURCE_DIR}/tests/scripts/gltf_anim_check.py)
set(_ga_step ${CAD2SG_E2E_OUT}/moving/f1anim.step)
set(_ga_glb ${_ga_out}/f1anim.glb)
file(MAKE_DIRECTORY ${_ga_out})
add_test(NAME gltf_anim_convert COMMAND ${PYTHON3} ${_ga_py} convert $<TARGET_FILE:cad2sg> ${_ga_step} ${_ga_glb})
set_tests_properties(gltf_anim_convert PROPERTIES LABELS "e2e;gltf;moving" TIMEOUT 180
                     FIXTURES_REQUIRED moving_f1anim FIXTURES_SETUP gltf_anim_glb)
cad2sg_gltf_validate(gltf_anim_validate ${_ga_glb} gltf_anim_glb)
add_test(NAME gltf_anim_play
         COMMAND ${PYTHON3} ${_ga_py} play $<TARGET_FILE:cad2sg> ${_ga_step} ${_ga_glb} ${_ga_out}/play 16 192x144)
set_tests_properties(gltf_anim_play PROPERTIES LABELS "e2e;gltf;moving;render" TIMEOUT 240
                     FIXTURES_REQUIRED "moving_f1anim;gltf_anim_glb")
add_test(NAME gltf_anim_view COMMAND ${PYTHON3} ${_ga_py} view $<TARGET_FILE:cad2sg> ${_ga_glb})
set_tests_properties(gltf_anim_view PROPERTIES LABELS "e2e;gltf;moving;render" TIMEOUT 120 SKIP_RETURN_CODE 77
                     FIXTURES_REQUIRED gltf_anim_glb)

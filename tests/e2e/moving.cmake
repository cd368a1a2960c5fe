# Moving scenes (issue 15): bench plays f1anim's animation with dirty-path updates, and the
# conservative culling configurations stay pixel-identical to --cull none on every frame.
# Variables: CAD2SG_E2E_OUT, PYTHON3.
if(NOT TARGET cad2sg::render OR NOT TARGET cad2sg::samples)
  return()
endif()
set(_mv_out ${CAD2SG_E2E_OUT}/moving)
set(_mv_py ${PROJECT_SOURCE_DIR}/tests/scripts/moving_check.py)
add_test(NAME moving_gen_f1anim COMMAND ${PYTHON3} ${_mv_py} gen $<TARGET_FILE:cad2sg> ${_mv_out}/f1anim.step)
set_tests_properties(moving_gen_f1anim PROPERTIES LABELS "e2e;render;moving" TIMEOUT 180
                     FIXTURES_SETUP moving_f1anim)
add_test(NAME moving_f1anim_play
         COMMAND ${PYTHON3} ${_mv_py} play $<TARGET_FILE:cad2sg> ${_mv_out}/f1anim.step ${_mv_out}/play 24 256x192
                 vfc vfc,backface vfc,oq vfc,odt vfc,oq,tc vfc,chc++ vfc,chc++:sync vfc,hiz)
set_tests_properties(moving_f1anim_play PROPERTIES LABELS "e2e;render;moving" TIMEOUT 300
                     FIXTURES_REQUIRED moving_f1anim)
add_test(NAME moving_f1anim_follow
         COMMAND ${PYTHON3} ${_mv_py} follow $<TARGET_FILE:cad2sg> ${_mv_out}/f1anim.step ${_mv_out}/follow)
set_tests_properties(moving_f1anim_follow PROPERTIES LABELS "e2e;render;moving" TIMEOUT 180
                     FIXTURES_REQUIRED moving_f1anim)
add_test(NAME moving_f1anim_static
         COMMAND ${PYTHON3} ${_mv_py} static $<TARGET_FILE:cad2sg> ${_mv_out}/f1anim.step ${_mv_out}/static)
set_tests_properties(moving_f1anim_static PROPERTIES LABELS "e2e;render;moving" TIMEOUT 180
                     FIXTURES_REQUIRED moving_f1anim)

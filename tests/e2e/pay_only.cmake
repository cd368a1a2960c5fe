# Pay only for what the scene needs (issue 15; docs/pay-only.md): --cull auto stays
# pixel-identical to --cull none on the moving f1anim and runs both of its sides; the pass
# counters show the update pass only on a moving scene, no transparent pass without a
# transparent part and no GL query objects without an occlusion stage.
# Uses the f1anim file of moving.cmake (fixture moving_f1anim). Variables: CAD2SG_E2E_OUT, PYTHON3.
if(NOT TARGET cad2sg::render OR NOT TARGET cad2sg::samples)
  return()
endif()
set(_po_py ${PROJECT_SOURCE_DIR}/tests/scripts/pay_only_check.py)
set(_po_in ${CAD2SG_E2E_OUT}/moving/f1anim.step)
add_test(NAME pay_only_f1anim_play
         COMMAND ${PYTHON3} ${_po_py} play $<TARGET_FILE:cad2sg> ${_po_in} ${CAD2SG_E2E_OUT}/pay_only/play 24 192x144)
set_tests_properties(pay_only_f1anim_play PROPERTIES LABELS "e2e;render;moving" TIMEOUT 300
                     FIXTURES_REQUIRED moving_f1anim)
add_test(NAME pay_only_f1anim_static
         COMMAND ${PYTHON3} ${_po_py} static $<TARGET_FILE:cad2sg> ${_po_in} ${CAD2SG_E2E_OUT}/pay_only/static)
set_tests_properties(pay_only_f1anim_static PROPERTIES LABELS "e2e;render;moving" TIMEOUT 180
                     FIXTURES_REQUIRED moving_f1anim)

# `cad2sg study` end-to-end (tests/scripts/study_check.py): --quick studies on small scenes
# (the gearbox sample, a synthetic city, a small corpus STEP file): every output file, rows =
# cells, results.csv equal to results.json, medians / ratios consistent with the raw repeats,
# resume after an interrupted run, exit 64 / 3, and report.html rendered by headless Chromium
# with the plots visible. Variables: CAD2SG_E2E_OUT, CAD2SG_CORPUS_DIR, PYTHON3.
if(NOT TARGET cad2sg::render OR NOT TARGET cad2sg::samples)
  return()
endif()
set(_st_py ${PROJECT_SOURCE_DIR}/tests/scripts/study_check.py)
set(_st_out ${CAD2SG_E2E_OUT}/study)

function(cad2sg_study_test name)
  add_test(NAME study_${name} COMMAND ${PYTHON3} ${_st_py} ${name} $<TARGET_FILE:cad2sg> ${_st_out}/${name} ${ARGN})
  set_tests_properties(study_${name} PROPERTIES LABELS "e2e;study" SKIP_RETURN_CODE 77 TIMEOUT 240)
endfunction()

cad2sg_study_test(structure)
cad2sg_study_test(culling)
cad2sg_study_test(resume)
cad2sg_study_test(errors)
cad2sg_study_test(browser)
# Spheres: the linear deflection, not the angular one, decides the triangles there.
set(_st_step ${CAD2SG_CORPUS_DIR}/step/bug24283_spheres.stp)
if(EXISTS ${_st_step})
  cad2sg_study_test(tessellation ${_st_step})
endif()

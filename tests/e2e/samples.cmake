# Sample scenes end-to-end through the real CLI (tests/scripts/samples_check.py): each sample
# at a small scale is generated (`cad2sg samples NAME -o X.step --scale S --seed 1`), converted
# (`cad2sg X.step -o X.glb --json X.json`), the glb passes the Khronos validator with 0 errors,
# `cad2sg info X.step --json` gives the part and unique-part counts, depth and bounds that
# `cad2sg samples NAME --list --json --scale S` says were designed, and a second CLI run with
# the same seed gives the same bytes (another seed, another file). Plus `--list`, `--describe`
# and bad input (exit 64 / 3, nothing left behind).
# Variables: CAD2SG_E2E_OUT, CAD2SG_GLTF_VALIDATOR, PYTHON3.
if(NOT TARGET cad2sg_samples)
  return()
endif()
find_program(CAD2SG_NODE node)
set(_sm_py ${PROJECT_SOURCE_DIR}/tests/scripts/samples_check.py)
set(_sm_out ${CAD2SG_E2E_OUT}/samples)
file(MAKE_DIRECTORY ${_sm_out})

# name | scale: a few hundred parts each, the character kept (every kind of part present).
set(_sm_cases
  "picker|0.02" "boombox|0.1" "f1|0.05" "f1anim|0.05" "city|0.05" "bigcity|0.02"
  "hardcases|0.1" "gearbox|1")
foreach(entry ${_sm_cases})
  string(REPLACE "|" ";" _p "${entry}")
  list(GET _p 0 _n)
  list(GET _p 1 _s)
  set(_step ${_sm_out}/${_n}.step)
  set(_glb ${_sm_out}/${_n}.glb)
  set(_json ${_sm_out}/${_n}.json)

  add_test(NAME samples_${_n}_generate
           COMMAND $<TARGET_FILE:cad2sg> samples ${_n} -o ${_step} --scale ${_s} --seed 1 --no-progress)
  set_tests_properties(samples_${_n}_generate PROPERTIES
    FIXTURES_SETUP samples_${_n}_step LABELS "e2e;samples" TIMEOUT 120)

  add_test(NAME samples_${_n}_convert
           COMMAND $<TARGET_FILE:cad2sg> ${_step} -o ${_glb} --json ${_json})
  set_tests_properties(samples_${_n}_convert PROPERTIES
    FIXTURES_REQUIRED samples_${_n}_step FIXTURES_SETUP samples_${_n}_glb
    LABELS "e2e;samples" TIMEOUT 120)

  if(CAD2SG_NODE)
    # validator exit code 2 = gltf-validator not installed: a skip, not a pass.
    add_test(NAME samples_${_n}_validate COMMAND ${CAD2SG_NODE} ${CAD2SG_GLTF_VALIDATOR} ${_glb})
    set_tests_properties(samples_${_n}_validate PROPERTIES
      FIXTURES_REQUIRED samples_${_n}_glb SKIP_RETURN_CODE 2 LABELS "e2e;samples;gltf" TIMEOUT 120)
  endif()

  add_test(NAME samples_${_n}_counts
           COMMAND ${PYTHON3} ${_sm_py} counts $<TARGET_FILE:cad2sg> ${_n} ${_s} ${_step} ${_json})
  set_tests_properties(samples_${_n}_counts PROPERTIES
    FIXTURES_REQUIRED "samples_${_n}_step;samples_${_n}_glb" LABELS "e2e;samples" TIMEOUT 120)

  add_test(NAME samples_${_n}_same_seed_same_bytes
           COMMAND ${PYTHON3} ${_sm_py} same $<TARGET_FILE:cad2sg> ${_n} ${_s} ${_step} ${_sm_out}/again)
  set_tests_properties(samples_${_n}_same_seed_same_bytes PROPERTIES
    FIXTURES_REQUIRED samples_${_n}_step LABELS "e2e;samples" TIMEOUT 120)
endforeach()

add_test(NAME samples_list COMMAND ${PYTHON3} ${_sm_py} list $<TARGET_FILE:cad2sg>)
add_test(NAME samples_describe COMMAND ${PYTHON3} ${_sm_py} describe $<TARGET_FILE:cad2sg> boombox 0.05)
add_test(NAME samples_bad_input COMMAND ${PYTHON3} ${_sm_py} bad $<TARGET_FILE:cad2sg> ${_sm_out}/bad)
add_test(NAME samples_detail COMMAND ${PYTHON3} ${_sm_py} detail $<TARGET_FILE:cad2sg> ${_sm_out}/detail)
set_tests_properties(samples_list samples_describe samples_bad_input samples_detail PROPERTIES
  LABELS "e2e;samples" TIMEOUT 120)

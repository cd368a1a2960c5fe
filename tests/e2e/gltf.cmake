# glTF writer/reader end-to-end tests: sample files written by the unit-test binary and
# real STEP conversions, checked with the Khronos validator (zero errors), with and without
# Draco, and read back.
find_program(CAD2SG_NODE node)
set(_gltf_out ${CAD2SG_E2E_OUT}/gltf)

# validator exit code 2 = gltf-validator not installed: a skip, not a pass.
function(cad2sg_gltf_validate name file fixture)
  if(NOT CAD2SG_NODE)
    return()
  endif()
  add_test(NAME ${name} COMMAND ${CAD2SG_NODE} ${CAD2SG_GLTF_VALIDATOR} ${file})
  set_tests_properties(${name} PROPERTIES FIXTURES_REQUIRED ${fixture} SKIP_RETURN_CODE 2
                       LABELS "e2e;gltf")
endfunction()

# Scenes built in code (shared meshes, mirrored instance, part at 1e6 m, transparency,
# material override, 32-bit indices), written by converters_tests.
if(TARGET converters_tests)
  add_test(NAME gltf_samples_write
           COMMAND converters_tests --gtest_filter=GltfSamples.WriteForValidator:GltfAnimationSamples.WriteForValidator)
  set_tests_properties(gltf_samples_write PROPERTIES
    ENVIRONMENT "CAD2SG_GLTF_SAMPLE_DIR=${_gltf_out}/samples"
    FIXTURES_SETUP gltf_samples LABELS "e2e;gltf")
  foreach(f assembly assembly_draco assembly_quant assembly_strips assembly_quant_strips far far_draco
          far_quant animated)
    foreach(ext glb gltf)
      cad2sg_gltf_validate(gltf_validate_sample_${f}_${ext} ${_gltf_out}/samples/${f}.${ext} gltf_samples)
    endforeach()
  endforeach()
endif()

# A real assembly: 18 instances of 5 parts must stay 5 glTF meshes. Only once the STEP
# importer exists (its placeholder file is gone).
set(_as1 ${CAD2SG_CORPUS_DIR}/step/as1-oc-214-mat.stp)
if(EXISTS ${_as1} AND NOT EXISTS ${PROJECT_SOURCE_DIR}/importers/src/step_placeholder.cpp)
  foreach(variant plain draco)
    set(_glb ${_gltf_out}/as1-${variant}.glb)
    set(_args ${_as1} -o ${_glb})
    set(_draco_check)
    if(variant STREQUAL draco)
      list(APPEND _args --draco)
      set(_draco_check --draco)
    endif()
    add_test(NAME gltf_as1_${variant}_convert COMMAND $<TARGET_FILE:cad2sg> ${_args})
    set_tests_properties(gltf_as1_${variant}_convert PROPERTIES
      FIXTURES_SETUP gltf_as1_${variant} LABELS "e2e;gltf")
    cad2sg_gltf_validate(gltf_as1_${variant}_validate ${_glb} gltf_as1_${variant})
    add_test(NAME gltf_as1_${variant}_shared_meshes
             COMMAND ${PYTHON3} ${PROJECT_SOURCE_DIR}/tests/scripts/gltf_check.py counts ${_glb}
                     --meshes 5 --instances 18 ${_draco_check})
    add_test(NAME gltf_as1_${variant}_read_back
             COMMAND ${PYTHON3} ${PROJECT_SOURCE_DIR}/tests/scripts/gltf_check.py same-parts
                     $<TARGET_FILE:cad2sg> ${_as1} ${_glb})
    set_tests_properties(gltf_as1_${variant}_shared_meshes gltf_as1_${variant}_read_back PROPERTIES
      FIXTURES_REQUIRED gltf_as1_${variant} LABELS "e2e;gltf")
  endforeach()
endif()

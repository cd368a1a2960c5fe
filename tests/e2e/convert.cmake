# `cad2sg convert` end-to-end: restructure real and generated assemblies, check with
# `cad2sg info --json` that the parts survive, and validate the glb with the Khronos
# validator. Variables: CAD2SG_E2E_OUT, CAD2SG_CORPUS_DIR, CAD2SG_GLTF_VALIDATOR, PYTHON3.
find_program(CAD2SG_NODE node)
set(_conv_out ${CAD2SG_E2E_OUT}/convert)
file(MAKE_DIRECTORY ${_conv_out})
set(_conv_py ${PROJECT_SOURCE_DIR}/tests/scripts/convert_check.py)

# name, input, output glb, max depth (-1: any), fixture of the input (or ""), convert args.
function(cad2sg_convert_test name input glb max_depth input_fixture)
  add_test(NAME convert_${name}
           COMMAND ${PYTHON3} ${_conv_py} roundtrip $<TARGET_FILE:cad2sg> ${input} ${glb} ${max_depth}
                   -- ${ARGN})
  set_tests_properties(convert_${name} PROPERTIES FIXTURES_SETUP convert_${name} LABELS "e2e;convert")
  if(input_fixture)
    set_tests_properties(convert_${name} PROPERTIES FIXTURES_REQUIRED ${input_fixture})
  endif()
  if(CAD2SG_NODE)
    add_test(NAME convert_${name}_validate COMMAND ${CAD2SG_NODE} ${CAD2SG_GLTF_VALIDATOR} ${glb})
    # validator exit code 2 = gltf-validator not installed: a skip, not a pass.
    set_tests_properties(convert_${name}_validate PROPERTIES FIXTURES_REQUIRED convert_${name}
                         SKIP_RETURN_CODE 2 LABELS "e2e;convert")
  endif()
endfunction()

# A generated OBJ assembly (60 cube parts): needs only the OBJ importer.
set(_obj ${_conv_out}/cubes.obj)
add_test(NAME convert_make_obj COMMAND ${PYTHON3} ${_conv_py} make-obj ${_obj})
set_tests_properties(convert_make_obj PROPERTIES FIXTURES_SETUP convert_obj LABELS "e2e;convert")
cad2sg_convert_test(obj_octree4 ${_obj} ${_conv_out}/cubes-octree4.glb 4 convert_obj --structure octree:4)
cad2sg_convert_test(obj_bvh ${_obj} ${_conv_out}/cubes-bvh.glb -1 convert_obj --structure bvh --leaf-size 2)
cad2sg_convert_test(obj_flat_mesh_ops ${_obj} ${_conv_out}/cubes-flat.glb 1 convert_obj
                    --structure flat --weld --normals 30 --check --lod 0.5)
add_test(NAME convert_usage_errors COMMAND ${PYTHON3} ${_conv_py} usage $<TARGET_FILE:cad2sg> ${_obj} ${_conv_out})
set_tests_properties(convert_usage_errors PROPERTIES FIXTURES_REQUIRED convert_obj LABELS "e2e;convert")
add_test(NAME convert_help COMMAND ${PYTHON3} ${_conv_py} help $<TARGET_FILE:cad2sg>)
set_tests_properties(convert_help PROPERTIES LABELS "e2e;convert")

# A real STEP assembly, once the STEP importer exists (its placeholder file is gone).
set(_as1 ${CAD2SG_CORPUS_DIR}/step/as1-oc-214-mat.stp)
if(EXISTS ${_as1} AND NOT EXISTS ${PROJECT_SOURCE_DIR}/importers/src/step_placeholder.cpp)
  cad2sg_convert_test(as1_octree4 ${_as1} ${_conv_out}/as1-octree4.glb 4 "" --structure octree:4)
  cad2sg_convert_test(as1_depth2 ${_as1} ${_conv_out}/as1-depth2.glb 2 "" --structure depth:2)
  cad2sg_convert_test(as1_bvh_draco ${_as1} ${_conv_out}/as1-bvh-draco.glb -1 "" --structure bvh --draco)
  cad2sg_convert_test(as1_octree_mesh_ops ${_as1} ${_conv_out}/as1-octree.glb -1 ""
                      --structure octree --weld --normals 30 --lod 0.5,0.25 --check)
endif()
set(_motor ${CAD2SG_CORPUS_DIR}/step/as1_motor.step)
if(EXISTS ${_motor} AND NOT EXISTS ${PROJECT_SOURCE_DIR}/importers/src/step_placeholder.cpp)
  cad2sg_convert_test(motor_octree8 ${_motor} ${_conv_out}/motor-octree8.glb 8 "" --structure octree:8)
endif()

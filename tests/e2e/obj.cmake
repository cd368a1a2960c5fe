# OBJ import end-to-end: generated OBJ files through the real CLI. Part count (per `o`, or
# per `g` with --obj-groups), bounds and triangulated area are checked by
# tests/scripts/obj_check.py; the glb goes through the Khronos validator; every bad input
# exits 2 with the file and line in the message and leaves no output behind.
# Variables: CAD2SG_E2E_OUT, CAD2SG_GLTF_VALIDATOR, PYTHON3.
find_program(CAD2SG_NODE node)
set(_obj_out ${CAD2SG_E2E_OUT}/obj)
set(_obj_py ${PROJECT_SOURCE_DIR}/tests/scripts/obj_check.py)

add_test(NAME obj_make_inputs COMMAND ${PYTHON3} ${_obj_py} make ${_obj_out})
set_tests_properties(obj_make_inputs PROPERTIES FIXTURES_SETUP obj_inputs LABELS "e2e;obj")

foreach(mode objects groups)
  set(_args)
  if(mode STREQUAL "groups")
    set(_args --obj-groups)
  endif()
  set(_glb ${_obj_out}/parts-${mode}.glb)
  add_test(NAME obj_convert_${mode}
           COMMAND ${PYTHON3} ${_obj_py} convert $<TARGET_FILE:cad2sg> ${_obj_out}/parts.obj ${_glb} ${_args})
  set_tests_properties(obj_convert_${mode} PROPERTIES FIXTURES_REQUIRED obj_inputs
                       FIXTURES_SETUP obj_glb_${mode} LABELS "e2e;obj")
  if(CAD2SG_NODE)
    add_test(NAME obj_convert_${mode}_validate COMMAND ${CAD2SG_NODE} ${CAD2SG_GLTF_VALIDATOR} ${_glb})
    # validator exit code 2 = gltf-validator not installed: a skip, not a pass.
    set_tests_properties(obj_convert_${mode}_validate PROPERTIES FIXTURES_REQUIRED obj_glb_${mode}
                         SKIP_RETURN_CODE 2 LABELS "e2e;obj")
  endif()
endforeach()

# name, expected text on stderr
set(_obj_bad
  "zero_index|zero_index.obj: line 4: vertex index 0 is invalid"
  "out_of_range|out_of_range.obj: line 5: vertex index 7 is out of range"
  "nan|nan.obj: line 2: 'nan' is not a finite number"
  "inf|inf.obj: line 3: 'inf' is not a finite number"
  "short_face|short_face.obj: line 4: face has 2 vertex(es)"
  "truncated|truncated.obj: line 3: 'v' needs 3 coordinates, found 2"
  "binary|binary.obj: line 2: binary data"
  "empty|empty.obj: file is empty")
foreach(entry ${_obj_bad})
  string(REPLACE "|" ";" _parts "${entry}")
  list(GET _parts 0 _name)
  list(GET _parts 1 _text)
  add_test(NAME obj_bad_${_name}
           COMMAND ${PYTHON3} ${_obj_py} bad $<TARGET_FILE:cad2sg> ${_obj_out}/${_name}.obj
                   ${_obj_out}/bad-${_name}.glb "${_text}")
  set_tests_properties(obj_bad_${_name} PROPERTIES FIXTURES_REQUIRED obj_inputs LABELS "e2e;obj")
endforeach()

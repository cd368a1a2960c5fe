# cad2sg as a package (issue 19; scripts in tests/package/):
# * package_install: `cmake --install` into a temporary prefix; the consumer project
#   tests/package/consumer (find_package(cad2sg), all five targets) is configured, built and run
#   on a corpus STEP file and its part count compared with `cad2sg info --json`; again after
#   moving the prefix; no installed text file names the build or source tree; the moved tool and
#   Python module find their data.
# * package_deb: `cpack -G DEB`: control fields, Depends derived by dpkg-shlibdeps (checked
#   against the packages owning the executable's NEEDED libraries), file lists; unpacked into a
#   throwaway root, the tool and the module run from there.
# * package_python: the Python module against the CLI (tests/package/python_check.py).
# Variables: CAD2SG_E2E_OUT, CAD2SG_CORPUS_DIR, PYTHON3, Python3_EXECUTABLE, CAD2SG_PYTHON_MODULE.
set(_pk_dir ${PROJECT_SOURCE_DIR}/tests/package)
set(_pk_out ${CAD2SG_E2E_OUT}/package)
set(_pk_step ${CAD2SG_CORPUS_DIR}/step/as1-oc-214-mat.stp)
if(NOT EXISTS ${_pk_step})
  return()
endif()
# The interpreter the module is built for (Debian's); without the module, any python3.
set(_pk_python ${PYTHON3})
if(CAD2SG_PYTHON_MODULE)
  set(_pk_python ${Python3_EXECUTABLE})
endif()

# `cad2sg data`: the build tree's mirror of the run-time data; a missing file is exit 2 naming it.
add_test(NAME package_data_dir COMMAND $<TARGET_FILE:cad2sg> data samples/gearbox.step)
set_tests_properties(package_data_dir PROPERTIES LABELS "e2e;package"
  PASS_REGULAR_EXPRESSION "^${CMAKE_BINARY_DIR}/share/cad2sg/samples/gearbox.step\n$")
add_test(NAME package_data_missing COMMAND $<TARGET_FILE:cad2sg> data samples/none.step)
set_tests_properties(package_data_missing PROPERTIES LABELS "e2e;package" WILL_FAIL TRUE)
add_test(NAME package_data_missing_message COMMAND $<TARGET_FILE:cad2sg> data samples/none.step)
set_tests_properties(package_data_missing_message PROPERTIES LABELS "e2e;package"
  PASS_REGULAR_EXPRESSION "error: .*samples/none.step: no such file in cad2sg's data folder")

add_test(NAME package_install
         COMMAND ${_pk_python} ${_pk_dir}/package_check.py install ${CMAKE_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${_pk_out}/install ${_pk_step} ${_pk_python})
add_test(NAME package_deb
         COMMAND ${_pk_python} ${_pk_dir}/package_check.py deb ${CMAKE_BINARY_DIR} ${_pk_out}/deb
                 ${_pk_python})
set_tests_properties(package_install package_deb PROPERTIES LABELS "e2e;package" TIMEOUT 600)
if(CAD2SG_PYTHON_MODULE)
  add_test(NAME package_python
           COMMAND ${CMAKE_COMMAND} -E env --unset=CAD2SG_DATA_DIR
                   PYTHONPATH=${PROJECT_BINARY_DIR}/python
                   ${_pk_python} ${_pk_dir}/python_check.py $<TARGET_FILE:cad2sg> ${_pk_step}
                   ${_pk_out}/python)
  set_tests_properties(package_python PROPERTIES LABELS "e2e;package;python" TIMEOUT 600)
endif()

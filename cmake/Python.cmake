# The Python module (python/): built when pybind11 (Debian pybind11-dev) and the Python
# headers (python3-dev) are found; CAD2SG_PYTHON=OFF skips it.
option(CAD2SG_PYTHON "Build the Python module when pybind11 is found" ON)
set(CAD2SG_PYTHON_MODULE OFF)
if(CAD2SG_PYTHON)
  # Debian's interpreter rather than the first python3 on PATH (which may be a pyenv shim of
  # another build): the module must match the interpreter that imports it and the Debian
  # package's python3 dependency. Override with -DPython3_EXECUTABLE=...
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python the module is built for")
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(CAD2SG_PYTHON_MODULE ON)
    math(EXPR CAD2SG_PYTHON_NEXT_MINOR "${Python3_VERSION_MINOR} + 1")
    # Debian's layout for /usr (where /usr/bin/python3 looks); for another prefix point
    # PYTHONPATH at <prefix>/${CAD2SG_PYTHON_INSTALL_DIR}.
    set(CAD2SG_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
        "Where the Python module goes, relative to the prefix")
    message(STATUS "cad2sg: Python module for ${Python3_EXECUTABLE} (${Python3_VERSION}), pybind11 ${pybind11_VERSION}")
  else()
    message(STATUS "cad2sg: no Python module (needs pybind11-dev and python3-dev)")
  endif()
endif()

# The Python package's tests (pytest, python3-pytest), one CTest test per
# file, with Debian's interpreter and the package built into build/python.
set(ilc_python_env
  "PYTHONPATH=${ILC_PYTHON_DIR}"
  "ILC_BINARY=$<TARGET_FILE:ilc>"
  "OPENBLAS_NUM_THREADS=1"
  "PYTHONDONTWRITEBYTECODE=1")
foreach(name arrays workflows sweep compare_plants)
  add_test(NAME python.${name}
    COMMAND ${PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider
      ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${ilc_python_env}"
    LABELS python TIMEOUT 300)
endforeach()

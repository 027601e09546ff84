# The Python module as a user imports it: pytest (Debian's python3-pytest) on Debian's python3 with
# PYTHONPATH=build/python, comparing it with the activeaero driver on the same configurations.
# Under the sanitizers (dev preset) the module is instrumented, and python3 is not: ASan's runtime
# must then be loaded first (LD_PRELOAD), with libstdc++ beside it (python3 does not link it, and
# ASan resolves its __cxa_throw interceptor when it starts: without libstdc++ loaded by then, the
# first C++ exception aborts with "real___cxa_throw != 0"), and leak detection is off (the
# interpreter keeps its objects until exit by design; a leak check would report CPython's).
execute_process(COMMAND ${Python_EXECUTABLE} -c "import pytest" RESULT_VARIABLE pytest_missing OUTPUT_QUIET ERROR_QUIET)
if(pytest_missing)
  message(FATAL_ERROR "${Python_EXECUTABLE} cannot import pytest (Debian: python3-pytest; scripts/install-deps.sh)")
endif()

set(python_test_env
    PYTHONPATH=${PROJECT_BINARY_DIR}/python
    ACTIVEAERO_CLI=$<TARGET_FILE:activeaero>
    ACTIVEAERO_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    PYTHONDONTWRITEBYTECODE=1)
if(AERO_SANITIZE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE libasan
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE libstdcxx
                  OUTPUT_STRIP_TRAILING_WHITESPACE)
  list(APPEND python_test_env "LD_PRELOAD=${libasan} ${libstdcxx}" ASAN_OPTIONS=detect_leaks=0:abort_on_error=1)
endif()
add_test(NAME python:pytest
  COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python:pytest PROPERTIES ENVIRONMENT "${python_test_env}" TIMEOUT 600)

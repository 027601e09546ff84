# The Python module `activeaero` (pybind11, Debian's pybind11-dev), built for Debian's python3
# (python3-numpy, python3-pandas) into build/python/, so `PYTHONPATH=build/python python3 -c
# "import activeaero"` works; installed to <prefix>/${AERO_PYTHON_INSTALL_DIR}. docs/python.md.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Not whatever `python3` is first on PATH (a pyenv shim, a venv without numpy): Debian's.
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the activeaero module is built for")
endif()
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "AERO_BUILD_PYTHON: need Python 3 headers and pybind11 (Debian: python3-dev pybind11-dev; "
                      "scripts/install-deps.sh installs them), or configure with -DAERO_BUILD_PYTHON=OFF")
endif()
execute_process(COMMAND ${Python_EXECUTABLE} -c "import numpy, pandas" RESULT_VARIABLE numpy_missing
                OUTPUT_QUIET ERROR_QUIET)
if(numpy_missing)
  message(FATAL_ERROR "AERO_BUILD_PYTHON: ${Python_EXECUTABLE} cannot import numpy and pandas (Debian: "
                      "python3-numpy python3-pandas; scripts/install-deps.sh), or configure with -DAERO_BUILD_PYTHON=OFF")
endif()

# The libraries go into a shared module, so their code must be position independent.
set_target_properties(aero_core aero_models aero_solvers aero_app PROPERTIES POSITION_INDEPENDENT_CODE ON)

# NO_EXTRAS: no link-time optimisation or stripping (build time; the libraries are not LTO-built).
pybind11_add_module(activeaero_python MODULE NO_EXTRAS
  module.cpp
  config_bindings.cpp
  analysis_bindings.cpp
  simulation_bindings.cpp
  lti_bindings.cpp
)
# UNITY_BUILD: the four files compile as one translation unit; pybind11, Eigen and nlohmann's
# headers cost ~10 s of the ~13 s each file takes alone (release, gcc 12), so this saves ~35 s of
# CPU per preset on a cold build.
set_target_properties(activeaero_python PROPERTIES OUTPUT_NAME activeaero
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python UNITY_BUILD ON)
target_compile_definitions(activeaero_python PRIVATE AERO_VERSION="${PROJECT_VERSION}")
target_link_libraries(activeaero_python PRIVATE aero::app aero::build_flags)

set(AERO_PYTHON_INSTALL_DIR lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages
    CACHE STRING "Where `cmake --install` puts the activeaero module, relative to the prefix")
install(TARGETS activeaero_python LIBRARY DESTINATION ${AERO_PYTHON_INSTALL_DIR})

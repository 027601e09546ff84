# Catch2 v2 suites, one executable per layer so each links only what it tests.
include(Catch)

add_library(aero_catch_main OBJECT catch_main.cpp)
target_link_libraries(aero_catch_main PUBLIC Catch2::Catch2)

# Closed-form problems and helpers shared by the solver suites (tests/support/).
add_library(aero_test_support STATIC support/closed_form.cpp)
target_include_directories(aero_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(aero_test_support PUBLIC aero::core PRIVATE aero::build_flags)

function(aero_add_test_exe name)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:aero_catch_main>)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE Catch2::Catch2 aero::build_flags)
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES TIMEOUT 300)
endfunction()

aero_add_test_exe(test_core test_range_monitor.cpp test_lti.cpp test_linearize_trim.cpp test_integrator_interface.cpp test_step_metrics.cpp
  test_parameter.cpp
  test_controllers.cpp
  test_frequency_response.cpp
  test_lqr.cpp
  test_discretize.cpp)
target_link_libraries(test_core PRIVATE aero::core)
# Unity builds (cmake/AeroUnity.cmake): Catch2's and Eigen's headers parsed once per unit of five
# sources rather than once per source.
aero_unity_build(test_core 5)

aero_add_test_exe(test_solvers test_cvode.cpp test_conformance.cpp test_registry.cpp test_fixed_size_paths.cpp)
target_link_libraries(test_solvers PRIVATE aero::solvers aero_test_support Boost::headers)
target_compile_definitions(test_solvers PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# No unity build for test_solvers: as one unit at -O3, GCC 12 inlines its way to a false -Wnonnull
# in std::vector::assign (libstdc++'s memmove), and the unit saved only 7 s of CPU.

aero_add_test_exe(test_models test_seed_plant.cpp)
target_link_libraries(test_models PRIVATE aero::models)

aero_add_test_exe(test_app test_config.cpp test_parameter_docs.cpp test_open_loop.cpp test_closed_loop.cpp test_study.cpp
  test_concurrency.cpp
  test_lti_design.cpp test_linearization_study.cpp test_design.cpp test_sampled.cpp)
find_package(Threads REQUIRED)
target_link_libraries(test_app PRIVATE aero::app Boost::headers Threads::Threads)
target_compile_definitions(test_app PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
aero_unity_build(test_app 5)

aero_add_test_exe(test_static_loop test_static_loop.cpp)
target_link_libraries(test_static_loop PRIVATE aero::app)
target_compile_definitions(test_static_loop PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Its own executable: it replaces the global operator new to count allocations.
aero_add_test_exe(test_allocations test_allocations.cpp)
target_link_libraries(test_allocations PRIVATE aero::app)
target_compile_definitions(test_allocations PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Issue 13: the driver on a few hundred generated bad inputs (fixed seed), each within a time bound
# (fewer cases and a looser bound in the sanitizer build, which runs the driver ~10x slower).
aero_add_test_exe(test_bad_input test_bad_input.cpp)
target_link_libraries(test_bad_input PRIVATE aero::app fmt::fmt nlohmann_json::nlohmann_json)
if(AERO_SANITIZE)
  set(bad_input_cases 40)
  set(bad_input_limit_s 90)
else()
  set(bad_input_cases 300)
  set(bad_input_limit_s 10)
endif()
target_compile_definitions(test_bad_input PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  AERO_DRIVER="$<TARGET_FILE:activeaero>" AERO_BAD_INPUT_CASES=${bad_input_cases}
  AERO_BAD_INPUT_LIMIT_S=${bad_input_limit_s})
add_dependencies(test_bad_input activeaero)

# The driver, run as a user runs it: exit code, message, and no files left behind on error.
add_subdirectory(cli)
aero_add_test_exe(test_vehicle test_vehicle_plant.cpp)
target_link_libraries(test_vehicle PRIVATE aero::models)

# Issue 15: the traction capacity against closed forms and, on configs/high-fidelity.toml (read by
# the driver's configuration loader), against the plant's own Newton steady state.
aero_add_test_exe(test_capacity test_traction_capacity.cpp test_speed_feedforward.cpp)
target_link_libraries(test_capacity PRIVATE aero::app aero::models)
target_compile_definitions(test_capacity PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The installed CMake package, built against by a consumer project (examples/cpp).
add_subdirectory(install)

# The Python module, imported and compared with the driver by pytest (tests/python).
if(AERO_BUILD_PYTHON)
  add_subdirectory(python)
endif()

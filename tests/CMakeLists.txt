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

aero_add_test_exe(test_core test_lti.cpp test_linearize_trim.cpp test_integrator_interface.cpp test_step_metrics.cpp
  test_parameter.cpp
  test_controllers.cpp)
target_link_libraries(test_core PRIVATE aero::core)

aero_add_test_exe(test_solvers test_cvode.cpp test_conformance.cpp test_registry.cpp)
target_link_libraries(test_solvers PRIVATE aero::solvers aero_test_support Boost::headers)
target_compile_definitions(test_solvers PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

aero_add_test_exe(test_models test_seed_plant.cpp)
target_link_libraries(test_models PRIVATE aero::models)

aero_add_test_exe(test_app test_config.cpp test_parameter_docs.cpp test_open_loop.cpp test_closed_loop.cpp test_study.cpp
  test_concurrency.cpp
  test_linearization_study.cpp)
find_package(Threads REQUIRED)
target_link_libraries(test_app PRIVATE aero::app Boost::headers Threads::Threads)
target_compile_definitions(test_app PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Its own executable: it replaces the global operator new to count allocations.
aero_add_test_exe(test_allocations test_allocations.cpp)
target_link_libraries(test_allocations PRIVATE aero::app)
target_compile_definitions(test_allocations PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The driver, run as a user runs it: exit code, message, and no files left behind on error.
add_subdirectory(cli)
aero_add_test_exe(test_vehicle test_vehicle_plant.cpp)
target_link_libraries(test_vehicle PRIVATE aero::models)

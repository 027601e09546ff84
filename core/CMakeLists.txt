# aero::core — types, OdeProblem, the Integrator interface, LTI systems, linearisation, trim,
# step metrics. Depends on nothing of the project.
add_library(aero_core
  src/integrator.cpp
  src/trajectory.cpp
  src/range_monitor.cpp
  src/lti.cpp
  src/frequency_response.cpp
  src/root_locus.cpp
  src/linearize.cpp
  src/trim.cpp
  src/step_metrics.cpp
  src/lti_response.cpp
  src/lti_problem.cpp
  src/controllers.cpp
  src/closed_loop.cpp
  src/ode_system.cpp
  src/plant.cpp
  src/open_loop.cpp
  src/parameter.cpp
  src/lqr.cpp
  src/lq_design.cpp
  src/discretize.cpp
)
add_library(aero::core ALIAS aero_core)
target_include_directories(aero_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(aero_core PUBLIC Eigen3::Eigen PRIVATE fmt::fmt SLICOT::SLICOT $<BUILD_INTERFACE:aero::build_flags>)
# Unity build (cmake/AeroUnity.cmake): the 20 sources compile as two translation units of 10, so
# Eigen's headers are parsed and its decompositions (EigenSolver, RealSchur, ...) instantiated twice
# instead of in every source, and the two units keep both cores of a 2-core build busy.
aero_unity_build(aero_core 10)

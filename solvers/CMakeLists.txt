# aero::solvers — integration back ends behind aero::Integrator. Depends on aero::core only;
# never on aero::models. SUNDIALS and Boost are PRIVATE dependencies: no public header includes
# them (SUNDIALS stays in cvode/, uBLAS in odeint/rosenbrock4.cpp).
add_library(aero_solvers
  src/registry.cpp
  src/event_support.cpp
  cvode/cvode_integrator.cpp
  odeint/explicit_steppers.cpp
  odeint/rosenbrock4.cpp
  exact/exact_lti_integrator.cpp
)
add_library(aero::solvers ALIAS aero_solvers)
target_include_directories(aero_solvers PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(aero_solvers
  PUBLIC aero::core
  PRIVATE Boost::headers SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared fmt::fmt $<BUILD_INTERFACE:aero::build_flags>)

# odeint's Rosenbrock stepper is hard-wired to uBLAS, and Boost 1.74's uBLAS calls
# std::allocator<T>::construct/destroy, which C++20 removed (fixed in Boost 1.75 with
# allocator_traits). This one translation unit is therefore compiled as C++17; it exchanges only
# C++17-era types (Eigen, std::vector, std::string, std::function) with the rest of the library,
# whose layout libstdc++ keeps identical across -std modes.
set_source_files_properties(odeint/rosenbrock4.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
# No unity build here (cmake/AeroUnity.cmake): its sources share few instantiations, and one unit
# of the five C++20 sources took 51 s of CPU (release) against 47 s for them alone, on one core
# where alone cvode_integrator.cpp (30 s) and the others compile beside each other and aero_models.

# aero::models — physics: parameter structs and pure right-hand sides. Depends on aero::core only.
add_library(aero_models
  src/seed_plant.cpp
  src/vehicle_plant.cpp
  src/vehicle_system.cpp
  src/vehicle_static_loop.cpp
  src/vehicle_parameters.cpp
  src/traction_capacity.cpp
  src/speed_feedforward.cpp
)
add_library(aero::models ALIAS aero_models)
target_include_directories(aero_models PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(aero_models PUBLIC aero::core PRIVATE fmt::fmt Boost::headers $<BUILD_INTERFACE:aero::build_flags>)
# Unity build: one translation unit (cmake/AeroUnity.cmake); it compiles beside aero_solvers.
aero_unity_build(aero_models 6)

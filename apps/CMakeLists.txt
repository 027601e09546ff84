# aero::app — the driver's library: configuration (TOML), scenarios, reports, output files, CLI.
# It is the only library that sees both aero::models and aero::solvers. The `activeaero`
# executable is a thin main() around it; tests link aero::app to check configuration and
# scenarios in-process (nothing in core/, models/ or solvers/ depends on it).
add_library(aero_app
  src/config.cpp
  src/scenario.cpp
  src/output_files.cpp
  src/reports.cpp
  src/cli.cpp
  src/lti_input.cpp
  src/interrupt.cpp
  src/study.cpp
  src/parameter_docs.cpp
  src/lti_analysis.cpp
  src/lti_plots.cpp
  src/analyze.cpp
  src/design.cpp
  src/parallel.cpp
  src/spec_study.cpp
  src/sweep_spec.cpp
  src/study_journal.cpp
  src/linearization_study.cpp
  src/linearization_study_output.cpp
  src/linearization_study_plots.cpp
)
add_library(aero::app ALIAS aero_app)
target_include_directories(aero_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(aero_app PRIVATE AERO_VERSION="${PROJECT_VERSION}")
target_link_libraries(aero_app
  PUBLIC aero::models aero::solvers nlohmann_json::nlohmann_json
  PRIVATE CLI11::CLI11 tomlplusplus::tomlplusplus fmt::fmt aero::build_flags)

add_executable(activeaero main.cpp)
target_link_libraries(activeaero PRIVATE aero::app aero::build_flags)
# Unity build: the 20 sources as two translation units of 10 (cmake/AeroUnity.cmake).
aero_unity_build(aero_app 10)

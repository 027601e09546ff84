# activeaero-bench — Google Benchmark. Speed targets live here, never in unit tests.
add_executable(activeaero-bench bench_seed.cpp bench_solvers.cpp bench_closed_loop.cpp bench_study.cpp)
target_link_libraries(activeaero-bench PRIVATE aero::app benchmark::benchmark_main aero::build_flags)
target_compile_definitions(activeaero-bench PRIVATE AERO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# activeaero-bench — Google Benchmark. Speed targets live here, never in unit tests.
add_executable(activeaero-bench bench_seed.cpp bench_solvers.cpp bench_study.cpp)
target_link_libraries(activeaero-bench PRIVATE aero::app benchmark::benchmark_main aero::build_flags)

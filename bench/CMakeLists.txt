find_package(benchmark REQUIRED)

# Hot loops of the core layers on the paper's fleet (Sect. 5). Not run by `make test`:
#   ./build/bench/core_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(core_benchmark core_benchmark.cc)
target_link_libraries(core_benchmark PRIVATE fleetrhc_core benchmark::benchmark fleetrhc_warnings)

find_package(benchmark REQUIRED)

# Hot loops of the core layers on the paper's fleet (Sect. 5). Not run by `make test`:
#   ./build/bench/core_benchmark --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
add_executable(core_benchmark core_benchmark.cc)
target_link_libraries(core_benchmark PRIVATE fleetrhc_core benchmark::benchmark fleetrhc_warnings)

# phi3 on the paper's fleet, both backends (a dedicated CLI: medians and p95 over fixed zeta):
#   ./build/bench/phi3_benchmark [--count 20] [--r 25] [--ipopt 4]
add_executable(phi3_benchmark phi3_benchmark.cc)
target_compile_definitions(phi3_benchmark PRIVATE FLEETRHC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(phi3_benchmark PRIVATE fleetrhc_io fleetrhc_safety fleetrhc_warnings)

# The Polak-He direction subproblem: our SimplexQp against IPOPT on the same instances.
add_executable(qp_benchmark qp_benchmark.cc)
target_compile_definitions(qp_benchmark PRIVATE FLEETRHC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(qp_benchmark PRIVATE fleetrhc_io fleetrhc_safety benchmark::benchmark
                      fleetrhc_warnings)

# Solve time per RHC step for holding patterns of 4, 8 and 16 drones (median and p95):
#   ./build/bench/rhc_benchmark [--vehicles 4,8,16,32] [--steps 12] [--json OUT] [--long-horizon]
add_executable(rhc_benchmark rhc_benchmark.cc)
target_link_libraries(rhc_benchmark PRIVATE fleetrhc_io fleetrhc_warnings)

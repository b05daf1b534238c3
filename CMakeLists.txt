cmake_minimum_required(VERSION 3.22)
project(fleetrhc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FLEETRHC_BUILD_TESTS "Build the test suite" ON)
option(FLEETRHC_BUILD_BENCHMARKS "Build the benchmarks in bench/" ON)
option(FLEETRHC_WERROR "Treat warnings in fleetrhc's own code as errors" ON)
option(FLEETRHC_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang; see make fuzz)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)

# Warnings for our own targets only; third-party headers come in as SYSTEM.
add_library(fleetrhc_warnings INTERFACE)
target_compile_options(fleetrhc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual)
# GCC 12 reports false -Wrestrict positives inside libstdc++'s std::string (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(fleetrhc_warnings INTERFACE -Wno-restrict)
endif()
if(FLEETRHC_WERROR)
  target_compile_options(fleetrhc_warnings INTERFACE -Werror)
endif()

# Core library: models, discretization, problem. No I/O, no global state.
add_library(fleetrhc_core
  src/models/vehicle_model.cc
  src/models/unicycle.cc
  src/models/double_integrator.cc
  src/models/kinematic_bicycle.cc
  src/models/fixed_wing.cc
  src/discretization/time_grid.cc
  src/discretization/fleet.cc
  src/discretization/rollout.cc
  src/discretization/interval_rollout.cc
  src/problem/partials.cc
  src/problem/separation.cc
  src/problem/constraints.cc
  src/problem/costs.cc
  src/problem/fleet_problem.cc
  src/testing/gradient_check.cc
  src/common/parallel_for.cc
  src/common/output_file.cc
)
target_include_directories(fleetrhc_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(fleetrhc_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fleetrhc_core PUBLIC Eigen3::Eigen Threads::Threads PRIVATE fleetrhc_warnings)

# Problem-independent min-max solvers.
add_library(fleetrhc_optimization
  src/optimization/solver.cc
  src/optimization/simplex_qp.cc
  src/optimization/polak_he.cc
)
target_include_directories(fleetrhc_optimization PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(fleetrhc_optimization PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fleetrhc_optimization PUBLIC Eigen3::Eigen PRIVATE fleetrhc_warnings)

# The IPOPT backend, in its own target (like ifopt's backends).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
add_library(fleetrhc_ipopt src/optimization/ipopt_backend.cc)
target_include_directories(fleetrhc_ipopt PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fleetrhc_ipopt PUBLIC fleetrhc_optimization PRIVATE PkgConfig::IPOPT
                      fleetrhc_warnings)

# phi3 (42), and later psi (43) and certification: assembles problems from the layers below.
add_library(fleetrhc_safety
  src/safety/phi3_problem.cc
  src/safety/phi3.cc
  src/safety/phi3_bound.cc
  src/safety/phi3_starts.cc
  src/safety/encounters.cc
  src/safety/initial_state_sampler.cc
  src/safety/initial_state_domain.cc
  src/safety/psi_search.cc
  src/safety/psi_engine.cc
  src/safety/psi_structured.cc
  src/safety/psi_descent.cc
  src/safety/psi_hooke_jeeves.cc
  src/safety/psi_verification.cc
  src/safety/certification.cc
)
target_include_directories(fleetrhc_safety PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fleetrhc_safety PUBLIC fleetrhc_core fleetrhc_optimization fleetrhc_ipopt
                      Threads::Threads PRIVATE fleetrhc_warnings)

# phi3 evaluations over MPI ranks, when OpenMPI is present (the threaded build stays the
# default path: without mpirun nothing changes).
option(FLEETRHC_WITH_MPI "Build the MPI task runner when MPI is found" ON)
if(FLEETRHC_WITH_MPI)
  find_package(MPI COMPONENTS C)
endif()
if(MPI_C_FOUND)
  add_library(fleetrhc_mpi src/safety/mpi_task_runner.cc)
  target_include_directories(fleetrhc_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(fleetrhc_mpi PUBLIC fleetrhc_safety PRIVATE MPI::MPI_C fleetrhc_warnings)
  # The C API only (OpenMPI's mpi.h would pull in the removed C++ bindings).
  target_compile_definitions(fleetrhc_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()

# The controller of Algorithm 2.1: OCP 2.1, the fallback chain, the plant, scenarios.
add_library(fleetrhc_rhc
  src/rhc/ocp_problem.cc
  src/rhc/controller.cc
  src/rhc/plant.cc
  src/rhc/simulation.cc
)
target_include_directories(fleetrhc_rhc PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fleetrhc_rhc PUBLIC fleetrhc_safety PRIVATE fleetrhc_warnings)

# I/O: YAML configs, JSON documents and the SQLite result store.
add_library(fleetrhc_io
  src/io/yaml_reader.cc
  src/io/config.cc
  src/io/json_io.cc
  src/io/sqlite_store.cc
  src/io/scenario.cc
  src/io/sweep.cc
)
target_include_directories(fleetrhc_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fleetrhc_io PUBLIC fleetrhc_core fleetrhc_safety fleetrhc_rhc
                      nlohmann_json::nlohmann_json
                      PRIVATE yaml-cpp SQLite::SQLite3 fleetrhc_warnings)

# Figures (SVG and PNG) of rollouts, like the paper's Fig. 2, and snapshots and animations
# (GIF, MP4 through ffmpeg) of closed-loop runs, like Figs. 3-6. Cairo and giflib stay private.
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(GIF REQUIRED)  # no pkg-config file for giflib on Debian bookworm
add_library(fleetrhc_viz
  src/viz/figure_common.cc
  src/viz/trajectory_figure.cc
  src/viz/fleet_snapshot.cc
  src/viz/line_plot.cc
)
target_include_directories(fleetrhc_viz PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(fleetrhc_viz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(fleetrhc_viz PUBLIC fleetrhc_core PRIVATE PkgConfig::CAIRO GIF::GIF
                      fleetrhc_warnings)

add_subdirectory(apps/fleetrhc)

if(FLEETRHC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FLEETRHC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(FLEETRHC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

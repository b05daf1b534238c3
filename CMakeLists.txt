cmake_minimum_required(VERSION 3.22)
project(fleetrhc VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# As a subproject (add_subdirectory, FetchContent) fleetrhc builds its libraries and the CLI
# only: no tests, benchmarks or -Werror unless asked for.
option(FLEETRHC_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(FLEETRHC_BUILD_BENCHMARKS "Build the benchmarks in bench/" ${PROJECT_IS_TOP_LEVEL})
option(FLEETRHC_WERROR "Treat warnings in fleetrhc's own code as errors" ${PROJECT_IS_TOP_LEVEL})
option(FLEETRHC_BUILD_FUZZERS "Build the libFuzzer targets in fuzz/ (clang; see make fuzz)" OFF)
option(FLEETRHC_WITH_IPOPT "Build the IPOPT backend when IPOPT is found" ON)
option(FLEETRHC_WITH_VIZ "Build the figures (fleetrhc::viz) when Cairo and giflib are found" ON)
option(FLEETRHC_WITH_MPI "Build the MPI task runner when MPI is found" ON)
option(FLEETRHC_WITH_SQLITE "Build the SQLite result store (fleetrhc::sqlite) when SQLite is found" ON)
# Static libraries that can also go into shared objects (the Python module).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
if(FLEETRHC_BUILD_TESTS)
  enable_testing()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

# The optional components: each is dropped (with a message) when its library is missing.
if(FLEETRHC_WITH_IPOPT)
  pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)
endif()
if(FLEETRHC_WITH_VIZ)
  pkg_check_modules(CAIRO IMPORTED_TARGET cairo)
  find_package(GIF)  # no pkg-config file for giflib on Debian bookworm
endif()
if(FLEETRHC_WITH_MPI)
  find_package(MPI COMPONENTS C)
endif()
if(FLEETRHC_WITH_SQLITE)
  find_package(SQLite3)
endif()
set(FLEETRHC_HAVE_IPOPT ${IPOPT_FOUND})
set(FLEETRHC_HAVE_VIZ OFF)
if(CAIRO_FOUND AND GIF_FOUND)
  set(FLEETRHC_HAVE_VIZ ON)
endif()
set(FLEETRHC_HAVE_MPI ${MPI_C_FOUND})
set(FLEETRHC_HAVE_SQLITE ${SQLite3_FOUND})
foreach(component IPOPT VIZ MPI SQLITE)
  if(NOT FLEETRHC_HAVE_${component})
    message(STATUS "fleetrhc: component ${component} not built (its library was not found or "
                   "FLEETRHC_WITH_${component} is OFF)")
  endif()
endforeach()

# fleetrhc::<name> for each library, in the build tree as when installed.
set(FLEETRHC_LIBRARIES)
function(fleetrhc_library name)
  add_library(fleetrhc_${name} ${ARGN})
  add_library(fleetrhc::${name} ALIAS fleetrhc_${name})
  set_target_properties(fleetrhc_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(fleetrhc_${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
           $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  # The warnings are for fleetrhc's own sources, never a consumer's.
  target_link_libraries(fleetrhc_${name} PRIVATE $<BUILD_INTERFACE:fleetrhc_warnings>)
  set(FLEETRHC_LIBRARIES ${FLEETRHC_LIBRARIES} fleetrhc_${name} PARENT_SCOPE)
endfunction()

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
fleetrhc_library(core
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
target_link_libraries(fleetrhc_core PUBLIC Eigen3::Eigen Threads::Threads)

# Problem-independent min-max solvers.
fleetrhc_library(optimization
  src/optimization/solver.cc
  src/optimization/simplex_qp.cc
  src/optimization/polak_he.cc
  src/optimization/metric_qp.cc
)
target_link_libraries(fleetrhc_optimization PUBLIC Eigen3::Eigen)

# The IPOPT backend, in its own target (like ifopt's backends). Without IPOPT it is a stub
# whose SolveWithIpopt returns a failed status saying so.
if(FLEETRHC_HAVE_IPOPT)
  fleetrhc_library(ipopt src/optimization/ipopt_backend.cc src/optimization/ipopt_options.cc
                   src/optimization/minimax_solver.cc)
  target_link_libraries(fleetrhc_ipopt PRIVATE PkgConfig::IPOPT)
else()
  fleetrhc_library(ipopt src/optimization/ipopt_unavailable.cc src/optimization/ipopt_options.cc
                   src/optimization/minimax_solver.cc)
endif()
target_link_libraries(fleetrhc_ipopt PUBLIC fleetrhc_optimization)

# phi3 (42), psi (43) and certification: assembles problems from the layers below.
fleetrhc_library(safety
  src/safety/fleet_minimax.cc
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
target_link_libraries(fleetrhc_safety PUBLIC fleetrhc_core fleetrhc_optimization fleetrhc_ipopt
                      Threads::Threads)

# phi3 evaluations over MPI ranks, when OpenMPI is present (the threaded build stays the
# default path: without mpirun nothing changes).
if(FLEETRHC_HAVE_MPI)
  fleetrhc_library(mpi src/safety/mpi_task_runner.cc)
  target_link_libraries(fleetrhc_mpi PUBLIC fleetrhc_safety PRIVATE MPI::MPI_C)
  # The C API only (OpenMPI's mpi.h would pull in the removed C++ bindings).
  target_compile_definitions(fleetrhc_mpi PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()

# The controller of Algorithm 2.1: OCP 2.1, the fallback chain, the plant, scenarios.
fleetrhc_library(rhc
  src/rhc/controller.cc
  src/rhc/plant.cc
  src/rhc/simulation.cc
)
target_link_libraries(fleetrhc_rhc PUBLIC fleetrhc_safety)

# I/O: YAML configs and JSON documents.
fleetrhc_library(io
  src/io/yaml_reader.cc
  src/io/config.cc
  src/io/json_io.cc
  src/io/scenario.cc
  src/io/sweep.cc
  src/io/simulation_report.cc
)
target_link_libraries(fleetrhc_io PUBLIC fleetrhc_core fleetrhc_safety fleetrhc_rhc
                      nlohmann_json::nlohmann_json PRIVATE yaml-cpp)

# The SQLite result store (psi/certify --db): a search killed and rerun reuses its work.
if(FLEETRHC_HAVE_SQLITE)
  fleetrhc_library(sqlite src/io/sqlite_store.cc)
  target_link_libraries(fleetrhc_sqlite PUBLIC fleetrhc_io PRIVATE SQLite::SQLite3)
endif()

# Figures (SVG and PNG) of rollouts, like the paper's Fig. 2, and snapshots and animations
# (GIF, MP4 through ffmpeg) of closed-loop runs, like Figs. 3-6. Cairo and giflib stay private.
if(FLEETRHC_HAVE_VIZ)
  fleetrhc_library(viz
    src/viz/figure_common.cc
    src/viz/trajectory_figure.cc
    src/viz/fleet_snapshot.cc
    src/viz/line_plot.cc
    src/viz/replay.cc
  )
  target_link_libraries(fleetrhc_viz PUBLIC fleetrhc_core PRIVATE PkgConfig::CAIRO GIF::GIF)
endif()

# The command-line tool needs the figures and the result store.
if(FLEETRHC_HAVE_VIZ AND FLEETRHC_HAVE_SQLITE)
  add_subdirectory(apps/fleetrhc)
else()
  message(STATUS "fleetrhc: the command-line tool is not built (it needs the viz and sqlite "
                 "components)")
endif()

# The Python package (pybind11): the CLI's documents from the core, safety, rhc and io.
option(FLEETRHC_BUILD_PYTHON "Build the Python package when pybind11 is found" ON)
if(FLEETRHC_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "fleetrhc: the Python package is not built (pybind11-dev not found)")
  endif()
endif()

include(cmake/FleetrhcPackage.cmake)

if(FLEETRHC_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(FLEETRHC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(FLEETRHC_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

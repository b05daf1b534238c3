find_package(GTest REQUIRED)
if(NOT (FLEETRHC_HAVE_IPOPT AND FLEETRHC_HAVE_VIZ AND FLEETRHC_HAVE_SQLITE))
  message(FATAL_ERROR "fleetrhc: the test suite needs every component (IPOPT, Cairo, giflib, SQLite: "
                      "scripts/install-deps.sh installs them), or FLEETRHC_BUILD_TESTS=OFF")
endif()
include(GoogleTest)

# One executable per layer keeps link time low on two cores; one *_test.cc per unit.
function(fleetrhc_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  target_link_libraries(${name} PRIVATE fleetrhc_io GTest::gtest GTest::gtest_main fleetrhc_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

fleetrhc_test(common_test common/output_file_test.cc common/parallel_for_test.cc)
fleetrhc_test(models_test models/builtin_models_test.cc models/interval_test.cc)
fleetrhc_test(discretization_test discretization/time_grid_test.cc discretization/rollout_test.cc
              discretization/interval_rollout_test.cc)
fleetrhc_test(problem_test problem/separation_test.cc problem/constraints_test.cc
              problem/costs_test.cc problem/fleet_problem_test.cc)
fleetrhc_test(io_test io/config_test.cc io/json_io_test.cc io/sqlite_store_test.cc io/sweep_test.cc
              io/simulation_report_test.cc)
target_link_libraries(io_test PRIVATE fleetrhc_sqlite SQLite::SQLite3)  # and write foreign databases
fleetrhc_test(cli_test apps/cli_test.cc)
target_compile_definitions(cli_test PRIVATE
  FLEETRHC_CLI="$<TARGET_FILE:fleetrhc>"
  FLEETRHC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_test fleetrhc)
target_compile_definitions(io_test PRIVATE FLEETRHC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
fleetrhc_test(allocation_test discretization/allocation_test.cc)
target_link_libraries(allocation_test PRIVATE fleetrhc_safety)
fleetrhc_test(optimization_test optimization/test_problems.cc optimization/test_problems_test.cc
              optimization/simplex_qp_test.cc optimization/polak_he_test.cc)
target_link_libraries(optimization_test PRIVATE fleetrhc_optimization)
fleetrhc_test(ipopt_test optimization/ipopt_backend_test.cc optimization/minimax_solver_test.cc
              optimization/test_problems.cc)
target_link_libraries(ipopt_test PRIVATE fleetrhc_ipopt)
fleetrhc_test(safety_test safety/phi3_test.cc safety/phi3_bound_test.cc safety/initial_state_sampler_test.cc
              safety/psi_search_test.cc safety/fleet_minimax_test.cc)
target_link_libraries(safety_test PRIVATE fleetrhc_safety)
target_include_directories(safety_test PRIVATE ${PROJECT_SOURCE_DIR}/src)  # phi3_starts.h
fleetrhc_test(viz_test viz/trajectory_figure_test.cc viz/fleet_snapshot_test.cc
              viz/line_plot_test.cc viz/replay_test.cc)
target_link_libraries(viz_test PRIVATE fleetrhc_viz PkgConfig::CAIRO GIF::GIF)  # reads back
fleetrhc_test(rhc_test rhc/ocp_problem_test.cc rhc/pair_filter_test.cc rhc/plant_test.cc rhc/controller_test.cc rhc/robust_test.cc
              rhc/simulation_test.cc)
target_link_libraries(rhc_test PRIVATE fleetrhc_rhc)

# The installed package: cmake --install into a temporary prefix, then examples/cpp_consumer
# built against it with find_package(fleetrhc) gives the CLI's phi3.
add_test(NAME InstallTest.ConsumerBuildsAgainstTheInstalledPackageAndAgreesWithTheCli
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/consumer_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND})
set_tests_properties(InstallTest.ConsumerBuildsAgainstTheInstalledPackageAndAgreesWithTheCli
                     PROPERTIES TIMEOUT 600 RESOURCE_LOCK fleetrhc_install)

# The Debian package (make deb): its fields and files, and a consumer of the unpacked tree.
find_program(FLEETRHC_DPKG_DEB dpkg-deb)
if(FLEETRHC_DPKG_DEB)
  add_test(NAME InstallTest.DebianPackageHasItsFieldsAndFilesAndWorksUnpacked
           COMMAND bash ${PROJECT_SOURCE_DIR}/tests/install/deb_test.sh ${PROJECT_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR} ${CMAKE_COMMAND} ${CMAKE_CPACK_COMMAND})
  set(FLEETRHC_TEST_PYTHON_MODULE 0)
  if(TARGET _fleetrhc)
    set(FLEETRHC_TEST_PYTHON_MODULE 1)
  endif()
  # Both install tests run the build's install script, which writes install_manifest.txt.
  set_tests_properties(InstallTest.DebianPackageHasItsFieldsAndFilesAndWorksUnpacked PROPERTIES
                       TIMEOUT 600 RESOURCE_LOCK fleetrhc_install
                       ENVIRONMENT "FLEETRHC_TEST_PYTHON_MODULE=${FLEETRHC_TEST_PYTHON_MODULE}")
endif()

# The replay page (DIR/replay.html of simulate) in headless chromium.
add_test(NAME ReplayTest.PageDrawsInAHeadlessBrowserAndShowsTheSummary
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/viz/replay_browser_test.sh $<TARGET_FILE:fleetrhc>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(ReplayTest.PageDrawsInAHeadlessBrowserAndShowsTheSummary
                     PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)

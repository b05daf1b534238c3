add_executable(fleetrhc main.cc common.cc rollout_command.cc phi3_command.cc psi_command.cc challenge_command.cc
               simulate_command.cc montecarlo_command.cc progress.cc distributed.cc suggest.cc)
target_compile_definitions(fleetrhc PRIVATE FLEETRHC_VERSION="${PROJECT_VERSION}")
target_link_libraries(fleetrhc PRIVATE fleetrhc_io fleetrhc_sqlite fleetrhc_viz CLI11::CLI11 fleetrhc_warnings)
if(TARGET fleetrhc_mpi)
  target_compile_definitions(fleetrhc PRIVATE FLEETRHC_HAVE_MPI=1)
  target_link_libraries(fleetrhc PRIVATE fleetrhc_mpi)
endif()

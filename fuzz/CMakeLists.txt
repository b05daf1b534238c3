# libFuzzer targets (clang only): `make fuzz FUZZ_SECONDS=N` configures build-fuzz with clang,
# the whole project instrumented (-fsanitize=fuzzer-no-link,address,undefined), and runs each.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "FLEETRHC_BUILD_FUZZERS needs clang (CXX=clang++): libFuzzer is clang's")
endif()
add_custom_target(fuzz_targets)
foreach(name config scenario sweep json_inputs store)
  add_executable(${name}_fuzzer ${name}_fuzzer.cc)
  target_link_libraries(${name}_fuzzer PRIVATE fleetrhc_io fleetrhc_sqlite fleetrhc_warnings)
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_targets ${name}_fuzzer)
endforeach()

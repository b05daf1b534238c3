# A project that uses an installed fleetrhc:
#   cmake -S examples/cpp_consumer -B consumer -DCMAKE_PREFIX_PATH=/path/to/prefix
#   cmake --build consumer && consumer/phi3_of examples/paper_drones.yaml examples/paper_zeta.json
cmake_minimum_required(VERSION 3.22)
project(fleetrhc_consumer LANGUAGES CXX)

find_package(fleetrhc 0.1 REQUIRED COMPONENTS safety io)

add_executable(phi3_of main.cc)
target_compile_features(phi3_of PRIVATE cxx_std_20)
target_link_libraries(phi3_of PRIVATE fleetrhc::safety fleetrhc::io)

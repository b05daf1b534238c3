# The Python package: build/python/fleetrhc/ (PYTHONPATH=build/python python3 -c "import
# fleetrhc"), and installed into the interpreter's site-packages.
pybind11_add_module(_fleetrhc MODULE NO_EXTRAS src/module.cc)
target_link_libraries(_fleetrhc PRIVATE fleetrhc_io $<BUILD_INTERFACE:fleetrhc_warnings>)
set(FLEETRHC_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/fleetrhc)
set_target_properties(_fleetrhc PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${FLEETRHC_PYTHON_DIR})
add_custom_command(OUTPUT ${FLEETRHC_PYTHON_DIR}/__init__.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/fleetrhc/__init__.py
          ${FLEETRHC_PYTHON_DIR}/__init__.py
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fleetrhc/__init__.py)
add_custom_target(fleetrhc_python_files ALL DEPENDS ${FLEETRHC_PYTHON_DIR}/__init__.py)
add_dependencies(_fleetrhc fleetrhc_python_files)

# Debian's site directory for packages, under any prefix (not the multiarch libdir).
if(NOT DEFINED FLEETRHC_PYTHON_INSTALL_DIR)
  set(FLEETRHC_PYTHON_INSTALL_DIR lib/python3/dist-packages)
endif()
install(TARGETS _fleetrhc LIBRARY DESTINATION ${FLEETRHC_PYTHON_INSTALL_DIR}/fleetrhc)
install(FILES fleetrhc/__init__.py DESTINATION ${FLEETRHC_PYTHON_INSTALL_DIR}/fleetrhc)

if(FLEETRHC_BUILD_TESTS AND TARGET fleetrhc)  # the tests compare with the CLI
  add_test(NAME PythonTest.PackageAgreesWithTheCli
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(PythonTest.PackageAgreesWithTheCli PROPERTIES
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;FLEETRHC_CLI=$<TARGET_FILE:fleetrhc>;FLEETRHC_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
    TIMEOUT 600)
endif()

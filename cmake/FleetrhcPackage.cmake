# Installation: the libraries as fleetrhc::<name> (find_package(fleetrhc) with components),
# the headers, the CLI, a pkg-config file, and a Debian package through CPack.
include(CMakePackageConfigHelpers)

set(FLEETRHC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/fleetrhc)
install(TARGETS ${FLEETRHC_LIBRARIES} EXPORT fleetrhcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The headers of the components built.
set(FLEETRHC_HEADER_EXCLUDES)
if(NOT TARGET fleetrhc_sqlite)
  list(APPEND FLEETRHC_HEADER_EXCLUDES PATTERN sqlite_store.h EXCLUDE)
endif()
if(NOT TARGET fleetrhc_viz)
  list(APPEND FLEETRHC_HEADER_EXCLUDES PATTERN viz EXCLUDE)
endif()
if(NOT TARGET fleetrhc_mpi)
  list(APPEND FLEETRHC_HEADER_EXCLUDES PATTERN mpi_task_runner.h EXCLUDE)
endif()
install(DIRECTORY include/fleetrhc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${FLEETRHC_HEADER_EXCLUDES})
install(EXPORT fleetrhcTargets NAMESPACE fleetrhc:: DESTINATION ${FLEETRHC_CMAKE_DIR})
if(TARGET fleetrhc)
  install(TARGETS fleetrhc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES LICENSE README.md CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
# Debian's place for the licence of a package.
install(FILES LICENSE DESTINATION ${CMAKE_INSTALL_DOCDIR} RENAME copyright)
install(DIRECTORY examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/fleetrhc/examples)

# The components a consumer may ask for (find_package(fleetrhc COMPONENTS viz mpi)).
set(FLEETRHC_COMPONENTS)
foreach(library ${FLEETRHC_LIBRARIES})
  string(REPLACE "fleetrhc_" "" component ${library})
  list(APPEND FLEETRHC_COMPONENTS ${component})
endforeach()
configure_package_config_file(cmake/fleetrhcConfig.cmake.in
  ${PROJECT_BINARY_DIR}/fleetrhcConfig.cmake INSTALL_DESTINATION ${FLEETRHC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/fleetrhcConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/fleetrhcConfig.cmake
              ${PROJECT_BINARY_DIR}/fleetrhcConfigVersion.cmake
        DESTINATION ${FLEETRHC_CMAKE_DIR})

# pkg-config: the libraries are static, so their private dependencies go in *.private.
set(FLEETRHC_PC_LIBS)
foreach(library fleetrhc_sqlite fleetrhc_io fleetrhc_viz fleetrhc_rhc fleetrhc_mpi fleetrhc_safety fleetrhc_ipopt
                fleetrhc_optimization fleetrhc_core)
  if(TARGET ${library})
    string(APPEND FLEETRHC_PC_LIBS " -l${library}")
  endif()
endforeach()
set(FLEETRHC_PC_REQUIRES_PRIVATE "yaml-cpp")
set(FLEETRHC_PC_LIBS_PRIVATE "-pthread")
if(FLEETRHC_HAVE_IPOPT)
  string(APPEND FLEETRHC_PC_REQUIRES_PRIVATE " ipopt")
endif()
if(FLEETRHC_HAVE_VIZ)
  string(APPEND FLEETRHC_PC_REQUIRES_PRIVATE " cairo")
  string(APPEND FLEETRHC_PC_LIBS_PRIVATE " -lgif")
endif()
if(FLEETRHC_HAVE_MPI)
  string(APPEND FLEETRHC_PC_REQUIRES_PRIVATE " ompi-c")
endif()
if(FLEETRHC_HAVE_SQLITE)
  string(APPEND FLEETRHC_PC_REQUIRES_PRIVATE " sqlite3")
endif()
# Relative to the .pc file, so that the installation can move (cmake --install --prefix).
string(REGEX REPLACE "[^/]+" ".." FLEETRHC_PC_UP "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
configure_file(cmake/fleetrhc.pc.in ${PROJECT_BINARY_DIR}/fleetrhc.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/fleetrhc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# cpack -G DEB in the build directory (make deb): a development package, since the libraries
# are static and the headers are the API.
set(CPACK_PACKAGE_NAME fleetrhc)
set(CPACK_PACKAGE_VENDOR "the fleetrhc authors")
# Whoever builds a package to hand out sets the maintainer (cmake -DFLEETRHC_MAINTAINER=...).
set(FLEETRHC_MAINTAINER "fleetrhc maintainers <maintainers@users.noreply.fleetrhc.example>"
    CACHE STRING "The Maintainer field of the Debian package")
set(CPACK_PACKAGE_CONTACT "${FLEETRHC_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${FLEETRHC_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Receding-horizon control of vehicle fleets with certified collision avoidance")
set(CPACK_PACKAGE_DESCRIPTION
    "fleetrhc computes the worst-case separation psi-bar(r) of a fleet of vehicles (Gonzalez &
Polak, 2010), certifies the smallest terminal separation r that keeps the fleet
collision-free for ever, and runs the receding-horizon controller of Algorithm 2.1 with
joins, operator interventions and a certified fallback. This package holds the command-line
tool, the static C++ libraries with their headers, the CMake package (find_package(fleetrhc))
and pkg-config file, the Python package, and the examples.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "libeigen3-dev, nlohmann-json3-dev, libyaml-cpp-dev")
if(FLEETRHC_HAVE_IPOPT)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", coinor-libipopt-dev")
endif()
if(FLEETRHC_HAVE_VIZ)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", libcairo2-dev, libgif-dev")
endif()
if(FLEETRHC_HAVE_MPI)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", libopenmpi-dev")
endif()
if(FLEETRHC_HAVE_SQLITE)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", libsqlite3-dev")
endif()
if(TARGET _fleetrhc)  # the Python module is built for one Python minor version
  math(EXPR _fleetrhc_next_minor "${Python_VERSION_MINOR} + 1")
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS
         ", python3 (>= ${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}),"
         " python3 (<< ${Python_VERSION_MAJOR}.${_fleetrhc_next_minor}), python3-numpy")
endif()
include(CPack)

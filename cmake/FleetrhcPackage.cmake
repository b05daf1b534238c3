# Installation: the libraries as fleetrhc::<name> (find_package(fleetrhc) with components),
# the headers, the CLI, a pkg-config file, and a Debian package through CPack.
include(CMakePackageConfigHelpers)

set(FLEETRHC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/fleetrhc)
install(TARGETS ${FLEETRHC_LIBRARIES} EXPORT fleetrhcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/fleetrhc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT fleetrhcTargets NAMESPACE fleetrhc:: DESTINATION ${FLEETRHC_CMAKE_DIR})
if(TARGET fleetrhc)
  install(TARGETS fleetrhc RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES LICENSE README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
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
foreach(library fleetrhc_io fleetrhc_viz fleetrhc_rhc fleetrhc_mpi fleetrhc_safety fleetrhc_ipopt
                fleetrhc_optimization fleetrhc_core)
  if(TARGET ${library})
    string(APPEND FLEETRHC_PC_LIBS " -l${library}")
  endif()
endforeach()
set(FLEETRHC_PC_REQUIRES_PRIVATE "yaml-cpp sqlite3")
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
# Relative to the .pc file, so that the installation can move (cmake --install --prefix).
string(REGEX REPLACE "[^/]+" ".." FLEETRHC_PC_UP "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
configure_file(cmake/fleetrhc.pc.in ${PROJECT_BINARY_DIR}/fleetrhc.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/fleetrhc.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# cpack -G DEB in the build directory (make deb): a development package, since the libraries
# are static and the headers are the API.
set(CPACK_PACKAGE_NAME fleetrhc)
set(CPACK_PACKAGE_VENDOR "the fleetrhc authors")
set(CPACK_PACKAGE_CONTACT "fleetrhc maintainers <fleetrhc@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Receding-horizon control of vehicle fleets with certified collision avoidance")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "libeigen3-dev, nlohmann-json3-dev, libyaml-cpp-dev, libsqlite3-dev")
if(FLEETRHC_HAVE_IPOPT)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", coinor-libipopt-dev")
endif()
if(FLEETRHC_HAVE_VIZ)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", libcairo2-dev, libgif-dev")
endif()
if(FLEETRHC_HAVE_MPI)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", libopenmpi-dev")
endif()
include(CPack)

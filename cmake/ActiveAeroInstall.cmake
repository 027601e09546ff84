# Install rules and the CMake package `ActiveAero`:
#   cmake --install build --prefix P   (or make install PREFIX=P)
# installs
#   P/lib/libaero_{core,models,solvers}.a           the libraries (static)
#   P/include/aero/{core,models,solvers}/*.hpp      their public headers (Eigen is their only dependency)
#   P/bin/activeaero                                the driver
#   P/lib/cmake/ActiveAero/                         ActiveAeroConfig.cmake, ActiveAeroConfigVersion.cmake and
#                                                   the exported targets ActiveAero::core, ::models, ::solvers
# A consumer writes find_package(ActiveAero REQUIRED) and links ActiveAero::solvers (and ::models
# for the project's plants); the config finds Eigen, SUNDIALS, Boost and fmt for them
# (examples/cpp is such a consumer; tests/install builds it against a fresh prefix).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(AERO_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/ActiveAero)

set_target_properties(aero_core PROPERTIES EXPORT_NAME core)
set_target_properties(aero_models PROPERTIES EXPORT_NAME models)
set_target_properties(aero_solvers PROPERTIES EXPORT_NAME solvers)

install(TARGETS aero_core aero_models aero_solvers EXPORT ActiveAeroTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/core/include/ ${PROJECT_SOURCE_DIR}/models/include/
                  ${PROJECT_SOURCE_DIR}/solvers/include/
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(TARGETS activeaero RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

install(EXPORT ActiveAeroTargets NAMESPACE ActiveAero:: DESTINATION ${AERO_CMAKE_INSTALL_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/ActiveAeroConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/ActiveAeroConfig.cmake
                              INSTALL_DESTINATION ${AERO_CMAKE_INSTALL_DIR})
# 0.x: a minor version may change the API, so only the same minor version is compatible.
write_basic_package_version_file(${PROJECT_BINARY_DIR}/ActiveAeroConfigVersion.cmake
                                 VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/ActiveAeroConfig.cmake ${PROJECT_BINARY_DIR}/ActiveAeroConfigVersion.cmake
              ${PROJECT_SOURCE_DIR}/cmake/FindSLICOT.cmake
        DESTINATION ${AERO_CMAKE_INSTALL_DIR})

cmake_minimum_required(VERSION 3.25)
project(ActiveAero VERSION 0.1.0 DESCRIPTION "Active aerodynamic traction control simulator" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(AERO_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AERO_WERROR "Treat warnings as errors" OFF)
option(AERO_BUILD_BENCH "Build the Google Benchmark executable" ON)
option(AERO_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang only; implies ASan + UBSan)" OFF)
option(AERO_BUILD_PYTHON "Build the Python module activeaero (python/; pybind11, numpy, pandas)" ON)

# Dependencies: Debian packages, installed by scripts/install-deps.sh.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# SUNDIALS: Debian's 6.4.1, or the same version from Debian's source package built with -O3 by
# scripts/build-sundials.sh (Debian's binary is unoptimised; README, "Performance"), preferred
# when it is there.
set(AERO_SUNDIALS_PREFIX "/opt/activeaero/sundials-6.4.1" CACHE PATH "An optimised SUNDIALS build (scripts/build-sundials.sh), preferred when present")
if(EXISTS "${AERO_SUNDIALS_PREFIX}/lib/cmake/sundials/SUNDIALSConfig.cmake")
  set(SUNDIALS_DIR "${AERO_SUNDIALS_PREFIX}/lib/cmake/sundials" CACHE PATH "SUNDIALS' CMake package" FORCE)
endif()
find_package(SUNDIALS 6.4 REQUIRED)
message(STATUS "SUNDIALS ${SUNDIALS_VERSION} from ${SUNDIALS_DIR}")
find_package(Boost 1.74 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(fmt REQUIRED)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
find_package(SLICOT REQUIRED)  # cmake/FindSLICOT.cmake: Debian's libslicot-dev, the Riccati solver (core/lqr)
include(AeroUnity)  # AERO_UNITY_BUILD, aero_unity_build()

# Warnings and sanitizers live in one INTERFACE target that every project target links.
add_library(aero_build_flags INTERFACE)
add_library(aero::build_flags ALIAS aero_build_flags)
target_compile_options(aero_build_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(AERO_WERROR)
  target_compile_options(aero_build_flags INTERFACE -Werror)
endif()
# GCC 12 reports false -Wrestrict positives inside std::string's operator+ at -O2/-O3
# (GCC bug 105329, fixed in GCC 13); keep the warning for other compilers.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(aero_build_flags INTERFACE -Wno-restrict)
endif()
if(AERO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AERO_FUZZ needs clang (libFuzzer); use the `fuzz` preset (clang++-14)")
  endif()
  # Coverage instrumentation for every library; the harnesses link libFuzzer's main.
  target_compile_options(aero_build_flags INTERFACE -fsanitize=fuzzer-no-link)
  set(AERO_SANITIZE ON)
endif()
if(AERO_SANITIZE)
  target_compile_options(aero_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  target_link_options(aero_build_flags INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(models)
add_subdirectory(solvers)
add_subdirectory(apps)
if(AERO_BUILD_PYTHON)
  add_subdirectory(python)
endif()
include(cmake/ActiveAeroInstall.cmake)  # install rules, the ActiveAero CMake package

if(AERO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

if(AERO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

include(CTest)
if(BUILD_TESTING)
  find_package(Catch2 2.13 REQUIRED)
  add_subdirectory(tests)
endif()

cmake_minimum_required(VERSION 3.25)
project(stepcal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(STEPCAL_WERROR "Treat compiler warnings as errors (CI builds)" OFF)
option(STEPCAL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(STEPCAL_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(STEPCAL_BUILD_TESTS "Build the test suite" ON)
option(STEPCAL_BUILD_BENCH "Build the benchmarks" ON)
# Unity builds of the libraries: their sources compiled a batch at a time, so the heavy
# headers (CLI11, nlohmann-json, Eigen, Asio) are parsed and their inline code generated
# once per batch instead of once per file; about half the CPU time of a clean build.
# Turn it off for a faster edit-compile loop on a single file.
option(STEPCAL_UNITY_BUILD "Compile the libraries' sources in batches (unity build)" ON)

# ccache when present: rebuilds in CI and on laptops are mostly cache hits.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

include(cmake/warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS system)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
find_package(SQLite3 REQUIRED)
find_package(doctest REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(tl-expected REQUIRED)

# Modules, bottom up (arrows only point down; see ../shared/design.md).
set(CMAKE_UNITY_BUILD ${STEPCAL_UNITY_BUILD})
set(CMAKE_UNITY_BUILD_BATCH_SIZE 8)
add_subdirectory(drivers)
add_subdirectory(nav)
add_subdirectory(storage)
add_subdirectory(app)
# Tests and benchmarks are one source file per executable: nothing to batch.
set(CMAKE_UNITY_BUILD OFF)
add_subdirectory(udev)  # rules for Xsens devices (installed with the udev component)

if(STEPCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(STEPCAL_BUILD_BENCH)
  add_subdirectory(bench)
endif()

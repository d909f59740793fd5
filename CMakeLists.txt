cmake_minimum_required(VERSION 3.25)
project(skyrelay VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Terrain-aware UAV relaying: coverage rasters, CS-FUB and offline RL")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SKYRELAY_BUILD_TESTS "Build the test suite" ON)
option(SKYRELAY_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(SKYRELAY_BUILD_LEARNING "Build the learning module (needs libtorch)" ON)
option(SKYRELAY_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
set(SKYRELAY_SANITIZE "" CACHE STRING "Sanitizers to build with: '', 'address,undefined' or 'thread'")

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(SkyrelayTargets)

# ---- third-party dependencies, all from Debian 12's archive -------------------------
find_package(embree 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(GDAL CONFIG REQUIRED)
find_package(PROJ CONFIG REQUIRED)  # map-scale check of a stack's CRS (terrain/crs.h)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenSSL REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_package(CGAL CONFIG REQUIRED)
# Open MPI (Debian libopenmpi-dev): only the apps link it; the engine stays free of MPI.
find_package(MPI REQUIRED COMPONENTS C)

add_subdirectory(engine)
add_subdirectory(learning)
add_subdirectory(apps)

if(SKYRELAY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SKYRELAY_FUZZ)
  # Instrument the libraries for coverage-guided fuzzing and the sanitizers.
  add_subdirectory(tests/fuzz)
endif()
if(SKYRELAY_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(benchmarks)
endif()

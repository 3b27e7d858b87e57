cmake_minimum_required(VERSION 3.25)
project(pfmc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PFMC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PFMC_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(PFMC_FUZZ "Build the libFuzzer targets (clang only) instead of the program, tests and benchmarks" OFF)
set(PFMC_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread (empty: none)")

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(CLI11 REQUIRED)
# The MPI runner (montecarlo/mpi_runner.hpp): on when MPI is found. Without
# it, or with PFMC_MPI=OFF, the program is the single-process one.
find_package(MPI COMPONENTS CXX QUIET)
option(PFMC_MPI "Build the MPI campaign runner into pfmc (needs MPI)" ${MPI_CXX_FOUND})
if(PFMC_MPI AND NOT MPI_CXX_FOUND)
  message(FATAL_ERROR "PFMC_MPI is ON but no MPI was found (Debian: libopenmpi-dev)")
endif()
message(STATUS "pfmc: MPI runner ${PFMC_MPI}")
if(PFMC_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(PFMC_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

# Link-time optimisation lets the step loop inline across core's files (its
# helpers are small and called per parafoil-step): 6 % per run, measured with
# bench/pfmc_bench. -fno-math-errno lets sqrt compile to the bare instruction;
# nothing in pfmc reads errno. Neither changes a result: there is no
# reassociation (no -ffast-math), and -ffp-contract=off forbids fusing a
# multiply and an add even where an instruction set with FMA is enabled (the
# step loop's AVX-512 build), so every build rounds every operation alike.
# Sanitizer builds (CMakePresets.json: asan, tsan) instrument every target and
# stop at the first report; link-time optimisation is off there, it only slows
# the build and blurs the reports.
if(PFMC_SANITIZE)
  add_compile_options(-fsanitize=${PFMC_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${PFMC_SANITIZE})
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
endif()
if(PFMC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PFMC_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
  set(PFMC_BUILD_TESTS OFF)
  set(PFMC_BUILD_BENCH OFF)
endif()
include(CheckIPOSupported)
check_ipo_supported(RESULT PFMC_IPO_SUPPORTED OUTPUT PFMC_IPO_ERROR)
if(PFMC_IPO_SUPPORTED AND NOT DEFINED CMAKE_INTERPROCEDURAL_OPTIMIZATION)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION ON)
endif()
add_compile_options(-fno-math-errno -ffp-contract=off)

# Warnings for our own targets only.
add_library(pfmc_warnings INTERFACE)
target_compile_options(pfmc_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)


add_subdirectory(core)
add_subdirectory(montecarlo)
if(PFMC_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(analysis)
add_subdirectory(app)

if(PFMC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PFMC_BUILD_BENCH)
  add_subdirectory(bench)
endif()

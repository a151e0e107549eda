cmake_minimum_required(VERSION 3.25)
project(xcsf-arm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(XCSFARM_WERROR "Treat warnings as errors" ON)
option(XCSFARM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(XCSFARM_BUILD_BENCH "Build the Google Benchmark suite" ON)
option(XCSFARM_BUILD_FUZZ "Build the libFuzzer targets (clang; the fuzz preset)" OFF)
set(XCSFARM_SANITIZE "" CACHE STRING
    "Sanitizers to build with: '', 'address,undefined', 'thread' (or, for fuzzing, 'address,undefined,fuzzer-no-link')")

# Warnings for every target of this project, as errors (XCSFARM_WERROR).
add_compile_options(-Wall -Wextra -Wpedantic)
# No fused multiply-add contraction: a * b + c rounds twice on every target, so code built for (or
# dispatched to) AVX2/AVX-512 computes the same bits as the x86-64 baseline (learners/xcsf.cpp's
# matching kernels rely on it; so does comparing results across machines).
add_compile_options(-ffp-contract=off)
# Lets tests forbid Eigen heap allocation in hot loops (Eigen::internal::set_is_malloc_allowed).
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
if(XCSFARM_WERROR)
  add_compile_options(-Werror)
endif()
if(XCSFARM_SANITIZE)
  add_compile_options(-fsanitize=${XCSFARM_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${XCSFARM_SANITIZE})
endif()

include(cmake/build_speed.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX HL)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

add_subdirectory(core)
add_subdirectory(arm)
add_subdirectory(learners)
add_subdirectory(engine)
add_subdirectory(cli)

if(XCSFARM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

if(XCSFARM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

if(XCSFARM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

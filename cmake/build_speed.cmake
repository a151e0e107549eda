# Compile time: precompiled third-party headers and unity builds. Neither changes what a binary
# computes (the Release engine gives the same bits either way: scripts/identical_results.py on the
# quick study), only how often the compiler parses and instantiates the same headers.
#
#   XCSFARM_PCH         precompile nlohmann/json and Eigen/Core (libraries), with CLI11 (cli/) or
#                       GoogleTest (tests/); one precompiled header per kind and build tree, reused
#                       by every target of that kind
#   XCSFARM_UNITY_BUILD compile each library and test binary as a few unity sources (batches of
#                       XCSFARM_UNITY_BATCH files, or a target's own batch size) instead of one
#                       object per file
#
# Both default to ON; turn them off (-DXCSFARM_UNITY_BUILD=OFF) for an edit-compile loop on one
# file, or to find an error that a unity batch hides.
option(XCSFARM_PCH "Precompile the heavy third-party headers" ON)
option(XCSFARM_UNITY_BUILD "Compile the libraries and tests as unity batches" ON)
set(XCSFARM_UNITY_BATCH 4 CACHE STRING "Files per unity source, unless a target sets its own")

# The headers of each kind: those the target's files include (directly or through the project's
# headers) nearly everywhere.
set(XCSFARM_PCH_lib <nlohmann/json.hpp> <Eigen/Core>)
set(XCSFARM_PCH_cli <nlohmann/json.hpp> <Eigen/Core> <CLI/CLI.hpp>)
set(XCSFARM_PCH_test <nlohmann/json.hpp> <Eigen/Core> <gtest/gtest.h>)
# Where those headers come from, for the targets that would not otherwise see one of them.
set(XCSFARM_PCH_LIBS_lib nlohmann_json::nlohmann_json Eigen3::Eigen)
set(XCSFARM_PCH_LIBS_cli nlohmann_json::nlohmann_json Eigen3::Eigen CLI11::CLI11)
set(XCSFARM_PCH_LIBS_test nlohmann_json::nlohmann_json Eigen3::Eigen GTest::gtest)

# xcsfarm_build_speed(TARGET KIND [BATCH n]): KIND is lib, cli or test. Under GCC each kind's
# precompiled header is compiled once, by a target of its own that compiles nothing else (so that
# no target waits for another's objects), and reused by every target of that kind: GCC accepts it
# where the flags are the same but for -D macros that the headers do not use, and -Winvalid-pch
# with -Werror makes any mismatch an error. Clang checks command-line macros against the
# header's, so under clang each target compiles its own.
function(xcsfarm_build_speed target kind)
  cmake_parse_arguments(PARSE_ARGV 2 arg "" "BATCH" "")
  if(XCSFARM_PCH)
    target_link_libraries(${target} PRIVATE ${XCSFARM_PCH_LIBS_${kind}})
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
      set(owner xcsfarm_pch_${kind})
      if(NOT TARGET ${owner})
        add_library(${owner} OBJECT ${PROJECT_SOURCE_DIR}/cmake/pch.cpp)
        target_link_libraries(${owner} PRIVATE ${XCSFARM_PCH_LIBS_${kind}})
        target_precompile_headers(${owner} PRIVATE ${XCSFARM_PCH_${kind}})
      endif()
      target_precompile_headers(${target} REUSE_FROM ${owner})
    else()
      target_precompile_headers(${target} PRIVATE ${XCSFARM_PCH_${kind}})
    endif()
  endif()
  if(XCSFARM_UNITY_BUILD)
    set(batch ${XCSFARM_UNITY_BATCH})
    if(arg_BATCH)
      set(batch ${arg_BATCH})
    endif()
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${batch})
  endif()
endfunction()

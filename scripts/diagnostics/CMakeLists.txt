# Issue 4 diagnostics, built out of tree against a release build of the project:
#   cmake -S scripts/diagnostics -B build/diagnostics -DCMAKE_BUILD_TYPE=Release
#   cmake --build build/diagnostics
cmake_minimum_required(VERSION 3.20)
project(xcsfarm_diagnostics CXX)
set(CMAKE_CXX_STANDARD 20)
set(XCSFARM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(XCSFARM_BUILD ${XCSFARM_ROOT}/build/release CACHE PATH "the project's release build")
find_package(Eigen3 REQUIRED)
find_package(nlohmann_json REQUIRED)
foreach(tool fields_vs_truth noise_floor iid_learning test_failures)
  add_executable(${tool} ${tool}.cpp)
  target_include_directories(${tool} PRIVATE ${XCSFARM_ROOT})
  target_link_libraries(${tool} PRIVATE ${XCSFARM_BUILD}/engine/libxcsfarm_engine.a
    ${XCSFARM_BUILD}/arm/libxcsfarm_arm.a ${XCSFARM_BUILD}/learners/libxcsfarm_learners.a
    Eigen3::Eigen nlohmann_json::nlohmann_json)
endforeach()

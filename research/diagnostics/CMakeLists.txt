# The research diagnostics (research/diagnostics/README.md), built out of tree against the
# libraries of the project's release build (build/release, made by `cmake --build --preset
# release`), from the repository root:
#   cmake -S research/diagnostics -B build/diagnostics -DCMAKE_BUILD_TYPE=Release
#   cmake --build build/diagnostics
# They are not part of the product build or the test suite.
cmake_minimum_required(VERSION 3.20)
project(xcsfarm_diagnostics C CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(XCSFARM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../..)
set(XCSFARM_BUILD ${XCSFARM_ROOT}/build/release CACHE PATH "the project's release build")
# The project's warnings, and the compile settings its libraries are built with (CMakeLists.txt at
# the root): no fused multiply-add contraction, Eigen's run-time allocation check.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off)
add_compile_definitions(EIGEN_RUNTIME_NO_MALLOC)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(TBB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX HL)
foreach(tool fields_vs_truth noise_floor iid_learning test_failures movement_anatomy population_fields babble_visits)
  add_executable(${tool} ${tool}.cpp)
  target_include_directories(${tool} PRIVATE ${XCSFARM_ROOT})
  target_link_libraries(${tool} PRIVATE ${XCSFARM_BUILD}/engine/libxcsfarm_engine.a
    ${XCSFARM_BUILD}/arm/libxcsfarm_arm.a ${XCSFARM_BUILD}/learners/libxcsfarm_learners.a
    Eigen3::Eigen nlohmann_json::nlohmann_json TBB::tbb HDF5::HDF5)
endforeach()

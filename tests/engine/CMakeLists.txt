add_executable(engine_test
  trial_config_test.cpp
  evaluation_test.cpp
  trial_test.cpp
  events_test.cpp
  checkpoint_test.cpp
  manifest_test.cpp
  results_h5_test.cpp
  slurm_test.cpp
  finite_records_test.cpp)
target_link_libraries(engine_test PRIVATE xcsfarm::engine GTest::gtest_main)
xcsfarm_build_speed(engine_test test)
# results_h5_test reads results.h5 back through the HDF5 C API.
target_link_libraries(engine_test PRIVATE HDF5::HDF5)
target_include_directories(engine_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(engine_test PRIVATE XCSFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(engine_test PROPERTIES LABELS fast)

# The scheduler: also built and run under ThreadSanitizer by `make test` (label "parallel").
add_executable(study_test study_test.cpp previous_release_test.cpp)
target_link_libraries(study_test PRIVATE xcsfarm::engine GTest::gtest_main)
xcsfarm_build_speed(study_test test)
target_include_directories(study_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(study_test PRIVATE XCSFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(study_test PROPERTIES LABELS parallel)

# Retests of a study's stored populations (runs a small study first, with two workers).
add_executable(retest_test retest_test.cpp)
target_link_libraries(retest_test PRIVATE xcsfarm::engine GTest::gtest_main HDF5::HDF5)
xcsfarm_build_speed(retest_test test)
target_include_directories(retest_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(retest_test PRIVATE XCSFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(retest_test PROPERTIES LABELS parallel)

# Its own binary: it replaces the global operator new to count every heap allocation.
add_executable(engine_no_alloc_test no_alloc_test.cpp)
target_link_libraries(engine_no_alloc_test PRIVATE xcsfarm::engine GTest::gtest_main)
xcsfarm_build_speed(engine_no_alloc_test test)
target_include_directories(engine_no_alloc_test PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(engine_no_alloc_test PROPERTIES LABELS fast)

# Injected write failures (engine/write_faults.hpp) at every write call of the result files and
# across a study's run.
add_executable(durability_test durability_test.cpp)
target_link_libraries(durability_test PRIVATE xcsfarm::engine GTest::gtest_main)
xcsfarm_build_speed(durability_test test)
target_include_directories(durability_test PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(durability_test PROPERTIES LABELS durability)
# Every integer option of the tables at its boundaries: refused by validation or run cleanly as a
# one-trial study (a few seconds: the largest accepted values run, e.g. a 1,000,000-step movement).
add_executable(integer_boundaries_test integer_boundaries_test.cpp)
target_link_libraries(integer_boundaries_test PRIVATE xcsfarm::engine GTest::gtest_main)
xcsfarm_build_speed(integer_boundaries_test test)
target_include_directories(integer_boundaries_test PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(integer_boundaries_test)
# Every number of the arm, of every body-change kind and of the single movement at its boundaries:
# refused by its JSON pointer beyond its range, run cleanly as a tiny trial within it.
add_executable(value_boundaries_test value_boundaries_test.cpp)
target_link_libraries(value_boundaries_test PRIVATE xcsfarm::engine GTest::gtest_main)
xcsfarm_build_speed(value_boundaries_test test)
target_include_directories(value_boundaries_test PRIVATE ${PROJECT_SOURCE_DIR})
gtest_discover_tests(value_boundaries_test)

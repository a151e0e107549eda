add_executable(engine_test
  trial_config_test.cpp
  offline_test_test.cpp
  trial_test.cpp
  checkpoint_test.cpp
  manifest_test.cpp)
target_link_libraries(engine_test PRIVATE xcsfarm::engine GTest::gtest_main)
target_include_directories(engine_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(engine_test PRIVATE XCSFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(engine_test)

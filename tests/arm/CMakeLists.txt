add_executable(arm_test
  arm_model_test.cpp
  kinematics_test.cpp
  task_space_test.cpp
  motor_test.cpp
  controller_test.cpp
  body_change_test.cpp)
target_link_libraries(arm_test PRIVATE xcsfarm::arm GTest::gtest_main)
xcsfarm_build_speed(arm_test test)
target_compile_definitions(arm_test PRIVATE XCSFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(arm_test PROPERTIES LABELS fast)

# Its own binary: it replaces the global operator new to count every heap allocation.
add_executable(arm_no_alloc_test no_alloc_test.cpp)
target_link_libraries(arm_no_alloc_test PRIVATE xcsfarm::arm GTest::gtest_main)
xcsfarm_build_speed(arm_no_alloc_test test)
gtest_discover_tests(arm_no_alloc_test PROPERTIES LABELS fast)

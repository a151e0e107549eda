# The command line with the seam of tests that make a trial fail (xcsf_arm_testing.cpp).
add_executable(xcsf-arm-testing xcsf_arm_testing.cpp)
target_link_libraries(xcsf-arm-testing PRIVATE xcsfarm::cli)
xcsfarm_build_speed(xcsf-arm-testing cli)

# End-to-end tests of the xcsf-arm command line: they run the real binary (and, where a trial must
# fail, xcsf-arm-testing).
add_executable(cli_test arm_command_test.cpp engine_commands_test.cpp output_rule_test.cpp
  slurm_command_test.cpp)
target_link_libraries(cli_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
xcsfarm_build_speed(cli_test test)
target_include_directories(cli_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(cli_test PRIVATE
  XCSFARM_CLI="$<TARGET_FILE:xcsf-arm>" XCSFARM_CLI_TESTING="$<TARGET_FILE:xcsf-arm-testing>"
  XCSFARM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(cli_test xcsf-arm xcsf-arm-testing)
gtest_discover_tests(cli_test)

# The study commands end to end (run, resume, status, merge, export; kills and signals).
add_executable(study_cli_test study_commands_test.cpp)
target_link_libraries(study_cli_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
xcsfarm_build_speed(study_cli_test test)
target_include_directories(study_cli_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(study_cli_test PRIVATE XCSFARM_CLI="$<TARGET_FILE:xcsf-arm>"
  XCSFARM_CLI_TESTING="$<TARGET_FILE:xcsf-arm-testing>")
add_dependencies(study_cli_test xcsf-arm xcsf-arm-testing)
if(XCSFARM_SANITIZE)
  target_compile_definitions(study_cli_test PRIVATE XCSFARM_SANITIZED=1)
endif()
gtest_discover_tests(study_cli_test PROPERTIES LABELS parallel)

# The bad-input corpus of tests/data/bad/ (cases.tsv): exit code 2, the field named, nothing created.
add_executable(bad_input_test bad_input_test.cpp)
target_link_libraries(bad_input_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest_main)
xcsfarm_build_speed(bad_input_test test)
target_include_directories(bad_input_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(bad_input_test PRIVATE XCSFARM_CLI="$<TARGET_FILE:xcsf-arm>"
  XCSFARM_BAD_INPUT_DIR="${PROJECT_SOURCE_DIR}/tests/data/bad")
add_dependencies(bad_input_test xcsf-arm)
# The cases are read from cases.tsv when the tests are listed: a changed corpus rebuilds the test,
# which lists them again.
set_property(SOURCE bad_input_test.cpp APPEND PROPERTY OBJECT_DEPENDS
  ${PROJECT_SOURCE_DIR}/tests/data/bad/cases.tsv)
gtest_discover_tests(bad_input_test)

# A study on a real, small tmpfs (mounted when the test may; skipped otherwise).
add_executable(full_disk_test full_disk_test.cpp)
target_link_libraries(full_disk_test PRIVATE xcsfarm::engine GTest::gtest_main)
xcsfarm_build_speed(full_disk_test test)
target_include_directories(full_disk_test PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(full_disk_test PRIVATE XCSFARM_CLI="$<TARGET_FILE:xcsf-arm>")
add_dependencies(full_disk_test xcsf-arm)
gtest_discover_tests(full_disk_test PROPERTIES LABELS durability)

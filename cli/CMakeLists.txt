# The command line: its subcommands as a library (so that tests can build it with their seams,
# tests/cli/xcsf_arm_testing.cpp) and the thin program.
add_library(xcsfarm_cli
  app.cpp
  common.cpp
  arm_command.cpp
  reach_command.cpp
  trial_command.cpp
  validate_command.cpp
  fit_command.cpp
  study_commands.cpp
  slurm_command.cpp
  reference_command.cpp
  retest_command.cpp)
add_library(xcsfarm::cli ALIAS xcsfarm_cli)
target_include_directories(xcsfarm_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(xcsfarm_cli
  PUBLIC xcsfarm::engine xcsfarm::arm CLI11::CLI11 nlohmann_json::nlohmann_json)
xcsfarm_build_speed(xcsfarm_cli cli)

add_executable(xcsf-arm main.cpp)
target_link_libraries(xcsf-arm PRIVATE xcsfarm::cli)

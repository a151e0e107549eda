add_executable(xcsf-arm
  main.cpp
  common.cpp
  arm_command.cpp
  reach_command.cpp
  trial_command.cpp
  validate_command.cpp
  fit_command.cpp
  study_commands.cpp
  slurm_command.cpp
  reference_command.cpp)
target_link_libraries(xcsf-arm PRIVATE
  xcsfarm::engine xcsfarm::arm CLI11::CLI11 nlohmann_json::nlohmann_json)

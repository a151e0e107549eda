add_library(xcsfarm_arm
  arm_model.cpp
  arm_json.cpp
  body_change.cpp
  kinematics.cpp
  task_space.cpp
  motor.cpp
  controller.cpp)
add_library(xcsfarm::arm ALIAS xcsfarm_arm)
target_include_directories(xcsfarm_arm PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(xcsfarm_arm
  PUBLIC xcsfarm::core Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json)
xcsfarm_build_speed(xcsfarm_arm lib)

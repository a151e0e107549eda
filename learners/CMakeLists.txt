# The learners know nothing of arms: they depend on core/ only.
add_library(xcsfarm_learners
  ellipsoid.cpp
  xcsf.cpp
  xcsf_evolution.cpp
  xcsf_export.cpp
  xcsf_matching.cpp
  xcsf_io.cpp
  xcsf_options.cpp)
add_library(xcsfarm::learners ALIAS xcsfarm_learners)
target_include_directories(xcsfarm_learners PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(xcsfarm_learners PUBLIC xcsfarm::core Eigen3::Eigen
                      nlohmann_json::nlohmann_json)
xcsfarm_build_speed(xcsfarm_learners lib)

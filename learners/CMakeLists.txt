# The learners know nothing of arms: they depend on core/ only.
add_library(xcsfarm_learners INTERFACE)
add_library(xcsfarm::learners ALIAS xcsfarm_learners)
target_include_directories(xcsfarm_learners INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(xcsfarm_learners INTERFACE xcsfarm::core Eigen3::Eigen)

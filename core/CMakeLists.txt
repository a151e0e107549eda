# Vocabulary shared by arm/ and learners/ without either depending on the other: the set of local
# linear models the controller consumes, and the random engine type passed into every component.
add_library(xcsfarm_core INTERFACE)
add_library(xcsfarm::core ALIAS xcsfarm_core)
target_include_directories(xcsfarm_core INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(xcsfarm_core INTERFACE Eigen3::Eigen nlohmann_json::nlohmann_json)

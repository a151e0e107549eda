# The engine (trial loop, manifests, scheduler, HDF5) depends on arm and learners, never the reverse.
add_library(xcsfarm_engine
  version.cpp
  trial_config.cpp
  learner.cpp
  offline_test.cpp
  trial.cpp
  manifest.cpp
  results_h5.cpp
  files.cpp
  study.cpp
  slurm.cpp)
add_library(xcsfarm::engine ALIAS xcsfarm_engine)
target_include_directories(xcsfarm_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(xcsfarm_engine PRIVATE
  XCSFARM_VERSION="${PROJECT_VERSION}" XCSFARM_GIT_COMMIT="${XCSFARM_GIT_COMMIT}")
target_link_libraries(xcsfarm_engine
  PUBLIC xcsfarm::arm xcsfarm::learners
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb HDF5::HDF5)

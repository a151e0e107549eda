# The engine (trial loop, manifests, scheduler, HDF5) depends on arm and learners, never the reverse.
add_library(xcsfarm_engine
  version.cpp
  trial_config.cpp
  trial_memory.cpp
  reference.cpp
  learner.cpp
  evaluation.cpp
  control_step.cpp
  trial.cpp
  manifest.cpp
  hdf5.cpp
  trial_file.cpp
  results_merge.cpp
  results_export.cpp
  retest.cpp
  files.cpp
  outputs.cpp
  write_faults.cpp
  progress.cpp
  stop.cpp
  study_dir.cpp
  study.cpp
  slurm.cpp)
add_library(xcsfarm::engine ALIAS xcsfarm_engine)
target_include_directories(xcsfarm_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(xcsfarm_engine PRIVATE XCSFARM_VERSION="${PROJECT_VERSION}")
# The git commit the binary is built from, for results' provenance (engine/version.cpp), written at
# every build so that it never lags behind the source.
set(XCSFARM_GIT_HEADER ${PROJECT_BINARY_DIR}/generated/engine/git_commit.hpp)
add_custom_target(xcsfarm_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${XCSFARM_GIT_HEADER}
          -P ${PROJECT_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${XCSFARM_GIT_HEADER}
  COMMENT "Checking the git commit")
add_dependencies(xcsfarm_engine xcsfarm_git_commit)
target_include_directories(xcsfarm_engine PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(xcsfarm_engine
  PUBLIC xcsfarm::arm xcsfarm::learners
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE TBB::tbb HDF5::HDF5)
xcsfarm_build_speed(xcsfarm_engine lib)
# Kept out of the unity batches: version.cpp includes the commit header, which changes with every
# commit (so a new commit recompiles that file alone); trial.cpp's checkpoint format number
# kTrialFormat would be ambiguous beside results_layout.hpp's trial-file format name.
set_source_files_properties(version.cpp trial.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

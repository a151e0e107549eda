include(GoogleTest)
add_subdirectory(arm)
add_subdirectory(cli)
add_subdirectory(learners)

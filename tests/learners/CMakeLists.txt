# XCSF tests
add_executable(learners_test
  ellipsoid_test.cpp
  rls_test.cpp
  xcsf_options_test.cpp
  xcsf_test.cpp
  xcsf_semantics_test.cpp
  xcsf_matching_test.cpp
  crossed_ridge_test.cpp)
target_link_libraries(learners_test PRIVATE xcsfarm::learners GTest::gtest_main)
xcsfarm_build_speed(learners_test test)
gtest_discover_tests(learners_test PROPERTIES LABELS fast)

# Its own binary: it replaces the global operator new to count every heap allocation.
add_executable(learners_no_alloc_test no_alloc_test.cpp)
target_link_libraries(learners_no_alloc_test PRIVATE xcsfarm::learners GTest::gtest_main)
xcsfarm_build_speed(learners_no_alloc_test test)
gtest_discover_tests(learners_no_alloc_test PROPERTIES LABELS fast)

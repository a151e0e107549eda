add_executable(xcsfarm_bench arm_bench.cpp)
target_link_libraries(xcsfarm_bench PRIVATE xcsfarm::arm benchmark::benchmark)
xcsfarm_build_speed(xcsfarm_bench lib)

add_executable(xcsfarm_learners_bench learners_bench.cpp)
target_link_libraries(xcsfarm_learners_bench PRIVATE xcsfarm::learners benchmark::benchmark)
xcsfarm_build_speed(xcsfarm_learners_bench lib)

add_executable(xcsfarm_engine_bench engine_bench.cpp)
target_link_libraries(xcsfarm_engine_bench PRIVATE xcsfarm::engine benchmark::benchmark)
xcsfarm_build_speed(xcsfarm_engine_bench lib)

add_executable(xcsfarm_bench arm_bench.cpp)
target_link_libraries(xcsfarm_bench PRIVATE xcsfarm::arm benchmark::benchmark)

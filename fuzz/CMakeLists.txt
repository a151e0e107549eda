# libFuzzer targets for the parsers of user input. Only with clang and the `fuzz` preset
# (XCSFARM_SANITIZE=address,undefined,fuzzer-no-link); scripts/fuzz.sh builds and runs them.
foreach(target manifest_fuzz arm_fuzz)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE xcsfarm_engine)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  xcsfarm_build_speed(${target} lib)
  target_compile_definitions(${target} PRIVATE XCSFARM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()

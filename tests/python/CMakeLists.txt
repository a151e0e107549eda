# results.h5 read with h5py under /usr/bin/python3 (the python3 first on PATH may lack h5py).
add_test(NAME python.results_h5
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_check.sh $<TARGET_FILE:xcsf-arm>)
set_tests_properties(python.results_h5 PROPERTIES SKIP_RETURN_CODE 77 LABELS python)

# analysis/plot.py and summary.py on a tiny study run by the real binary, and on bad input
# (check_analysis.py). Pure Python past the engine run, whose sanitized build results_h5 already
# covers, so they are registered in unsanitized builds only (release, debug).
if(NOT XCSFARM_SANITIZE)
  add_test(NAME python.analysis
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_analysis.py study
                   --engine $<TARGET_FILE:xcsf-arm> --source ${PROJECT_SOURCE_DIR})
  add_test(NAME python.analysis_bad_input
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_analysis.py bad-input
                   --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.analysis python.analysis_bad_input
                       PROPERTIES SKIP_RETURN_CODE 77 LABELS python TIMEOUT 300)
endif()

# scripts/bench.sh and analysis/plot_bench.py on three quick benchmarks (needs the bench binaries).
if(XCSFARM_BUILD_BENCH AND NOT XCSFARM_SANITIZE)
  add_test(NAME python.bench_report
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_bench.sh ${PROJECT_SOURCE_DIR}
                   ${PROJECT_BINARY_DIR}/bench)
  set_tests_properties(python.bench_report PROPERTIES LABELS python TIMEOUT 300)
endif()

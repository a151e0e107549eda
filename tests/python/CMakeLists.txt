# results.h5 read with h5py under /usr/bin/python3 (the python3 first on PATH may lack h5py).
add_test(NAME python.results_h5
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_check.sh $<TARGET_FILE:xcsf-arm>)
set_tests_properties(python.results_h5 PROPERTIES SKIP_RETURN_CODE 77 LABELS python)

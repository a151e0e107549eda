# `xcsf-arm slurm` against a real single-node Slurm started from Debian's packages
# (scripts/slurm_local.sh). Release-type builds only: it exercises the scheduler integration and
# the engine's SIGTERM checkpointing, which the sanitizer builds already cover in-process. Serial:
# its timings (a cancel mid-trial, a time limit) must not compete with other tests for the CPUs.
if(NOT XCSFARM_SANITIZE)
  add_test(NAME slurm.job_array
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh $<TARGET_FILE:xcsf-arm>
                   ${PROJECT_SOURCE_DIR})
  set_tests_properties(slurm.job_array PROPERTIES SKIP_RETURN_CODE 77 LABELS slurm TIMEOUT 900
                       RUN_SERIAL TRUE)
endif()

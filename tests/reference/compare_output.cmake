# Runs ENGINE with ARGS (a ;-list) and fails unless its output is the file EXPECTED byte for byte:
# the generated references (configs/manifest.schema.json, docs/OPTIONS.md) must be current.
execute_process(COMMAND ${ENGINE} ${ARGS} OUTPUT_VARIABLE output RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${ENGINE} ${ARGS} exited ${rc}")
endif()
file(READ ${EXPECTED} expected)
if(NOT output STREQUAL expected)
  message(FATAL_ERROR "${EXPECTED} is stale: it differs from what `xcsf-arm ${ARGS}` writes now. "
                      "Run `make reference` and commit the result.")
endif()

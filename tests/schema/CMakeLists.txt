# The manifest's JSON Schema (configs/manifest.schema.json) against the engine: check_schema.py
# validates the shipped configs and the examples with the schema and with `xcsf-arm validate`, and
# requires both verdicts to agree. It runs under /usr/bin/python3 (python3-jsonschema from apt) and
# is skipped (exit 77) when jsonschema is missing.
if(EXISTS /usr/bin/python3)
  add_test(NAME schema.check_schema
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_schema.py
                   --engine $<TARGET_FILE:xcsf-arm> --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(schema.check_schema PROPERTIES SKIP_RETURN_CODE 77 LABELS "python;schema" TIMEOUT 120)
else()
  message(STATUS "tests/schema: /usr/bin/python3 not found; the schema check is not run")
endif()

# The generated references must be what this build writes: the manifest's JSON Schema and the
# options reference are derived from the option descriptions, and committed for users who do not
# build (editors read the schema; docs/ links the reference).
foreach(pair "schema|configs/manifest.schema.json" "options|docs/OPTIONS.md")
  string(REPLACE "|" ";" parts ${pair})
  list(GET parts 0 command)
  list(GET parts 1 file)
  add_test(NAME reference.${command}_current
           COMMAND ${CMAKE_COMMAND} -DENGINE=$<TARGET_FILE:xcsf-arm> -DARGS=${command}
                   -DEXPECTED=${PROJECT_SOURCE_DIR}/${file}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/compare_output.cmake)
  set_tests_properties(reference.${command}_current PROPERTIES LABELS "fast;reference")
endforeach()

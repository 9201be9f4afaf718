# run_expect(RC PATTERN COMMAND...): runs COMMAND and fails unless it exits RC
# and its stdout + stderr match PATTERN (shared by the CLI test scripts).
function(run_expect expected_rc pattern)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL expected_rc)
    message(FATAL_ERROR "${ARGN}: exit ${rc}, expected ${expected_rc}\n${out}${err}")
  endif()
  if(NOT "${out}${err}" MATCHES "${pattern}")
    message(FATAL_ERROR "${ARGN}: output does not match '${pattern}':\n${out}${err}")
  endif()
endfunction()

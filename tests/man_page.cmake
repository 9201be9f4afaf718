# Each --option in a command's --help must appear in its man page.
function(check_documented man_file)  # ARGN: the command line that prints --help
  file(READ ${man_file} man)
  string(REPLACE "\\-" "-" man "${man}")
  execute_process(COMMAND ${ARGN} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${ARGN} --help failed")
  endif()
  string(REGEX MATCHALL "--[a-z][a-z-]*" options "${help}")
  list(REMOVE_DUPLICATES options)
  foreach(option ${options})
    string(FIND "${man}" "${option}" at)
    if(at EQUAL -1)
      message(FATAL_ERROR "${man_file} does not document ${option} of ${ARGN}")
    endif()
  endforeach()
endfunction()

check_documented(${MAN} ${FOGMAP} kernel)
check_documented(${MAN} ${FOGMAP} convolve)
check_documented(${MAN} ${FOGMAP} bench)
if(VIEWER)  # absent when configured with -DFOGMAP_BUILD_VIEWER=OFF
  check_documented(${VIEWER_MAN} ${VIEWER})
endif()

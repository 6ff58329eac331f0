# `ijpf bench filter` prints one JSON object on its last line with the design's keys, and bad
# options exit 2 with one line naming the option.
execute_process(COMMAND ${IJPF} bench filter --particles 2000 --iterations 50 --repeats 2
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ijpf bench filter failed (${rc}): ${err}")
endif()
string(STRIP "${out}" out)
string(REGEX REPLACE ".*\n" "" last "${out}")
foreach(key particles iterations repeats threads hz_mean hz_std)
  string(JSON value ERROR_VARIABLE jerr GET "${last}" ${key})
  if(jerr)
    message(FATAL_ERROR "last line has no '${key}': ${last}")
  endif()
endforeach()
string(JSON particles GET "${last}" particles)
string(JSON hz GET "${last}" hz_mean)
if(NOT particles EQUAL 2000 OR NOT hz GREATER 0)
  message(FATAL_ERROR "unexpected values: ${last}")
endif()

# Identification as in a run: a fresh filter per repeat, its first --moves moves.
execute_process(COMMAND ${IJPF} bench filter --identification --filter posterior --pose-dims 3 --particles 2000 --moves 3 --repeats 2
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ijpf bench filter --identification failed (${rc}): ${err}")
endif()
string(STRIP "${out}" out)
string(REGEX REPLACE ".*\n" "" last "${out}")
string(JSON mode GET "${last}" mode)
string(JSON iterations GET "${last}" iterations)
string(JSON rejected GET "${last}" rejected_moves)
string(JSON hz GET "${last}" hz_mean)
if(NOT mode STREQUAL "identification" OR NOT iterations EQUAL 3 OR NOT rejected EQUAL 0 OR NOT hz GREATER 0)
  message(FATAL_ERROR "unexpected identification values: ${last}")
endif()

execute_process(COMMAND ${IJPF} bench filter --particles 1
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(STRIP "${err}" err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "particles" OR err MATCHES "\n")
  message(FATAL_ERROR "bad --particles: expected exit 2 and one line naming it, got ${rc}: ${err}")
endif()

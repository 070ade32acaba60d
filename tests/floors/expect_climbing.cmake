# The floor check on a tree whose includes climb: it must fail and name
# each climbing line, and only those (tests/fixtures/floors_climbing).
execute_process(COMMAND "${CMAKE_COMMAND}" "-DARCMAS_SOURCE_DIR=${FIXTURE}" -P "${CHECK}"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(all "${out}${err}")
if(rc EQUAL 0)
  message(FATAL_ERROR "the floor check passed a tree whose includes climb:\n${all}")
endif()
foreach(expected "engine/src/base/climbs.hpp:2: base/ includes sim/"
                 "engine/include/arcmas/public.hpp:2: the public SDK includes config/"
                 "2 include(s) climb")
  string(FIND "${all}" "${expected}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the floor check's output lacks '${expected}':\n${all}")
  endif()
endforeach()
string(FIND "${all}" "sim/above.hpp" at)
if(NOT at EQUAL -1)
  message(FATAL_ERROR "the floor check refused an include that goes down:\n${all}")
endif()
message(STATUS "the floor check refused exactly the climbing includes")

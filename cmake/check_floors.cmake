# The engine's floors: a folder of engine/src may include only its own and
# the folders below it, in this order; the public SDK (engine/include) and
# the plugins include none of them. Run as a script:
#   cmake -DARCMAS_SOURCE_DIR=<tree> [-DARCMAS_FLOORS_STAMP=<file>] -P cmake/check_floors.cmake
# Every include that climbs is printed as "file:line: ..." and the script
# fails; ARCHITECTURE.md draws the same order.
cmake_minimum_required(VERSION 3.25)
set(ARCMAS_FLOORS base codec config output plugin plant llm sim run report campaign design)

if(NOT ARCMAS_SOURCE_DIR)
  message(FATAL_ERROR "check_floors: set ARCMAS_SOURCE_DIR to the source tree")
endif()

set(_violations "")
string(JOIN " < " _order_text ${ARCMAS_FLOORS})

# Appends a line for every #include "<floor>/..." in FILE that the rank
# MAX_RANK does not allow (-1: no floor at all is allowed).
function(_check_file file max_rank who)
  file(STRINGS "${file}" _lines)
  set(_n 0)
  foreach(_line IN LISTS _lines)
    math(EXPR _n "${_n} + 1")
    if(_line MATCHES "^[ \t]*#[ \t]*include[ \t]+\"([a-z_]+)/")
      set(_to "${CMAKE_MATCH_1}")
      list(FIND ARCMAS_FLOORS "${_to}" _to_rank)
      if(_to_rank GREATER max_rank)
        file(RELATIVE_PATH _rel "${ARCMAS_SOURCE_DIR}" "${file}")
        list(APPEND _violations "${_rel}:${_n}: ${who} includes ${_to}/, a floor above it (floors: ${_order_text})")
      endif()
    endif()
  endforeach()
  set(_violations "${_violations}" PARENT_SCOPE)
endfunction()

set(_rank 0)
foreach(_floor IN LISTS ARCMAS_FLOORS)
  file(GLOB_RECURSE _files "${ARCMAS_SOURCE_DIR}/engine/src/${_floor}/*.cpp" "${ARCMAS_SOURCE_DIR}/engine/src/${_floor}/*.hpp")
  foreach(_f IN LISTS _files)
    _check_file("${_f}" ${_rank} "${_floor}/")
  endforeach()
  math(EXPR _rank "${_rank} + 1")
endforeach()

# A folder of engine/src that is not a floor is a floor nobody placed.
file(GLOB _dirs LIST_DIRECTORIES true "${ARCMAS_SOURCE_DIR}/engine/src/*")
foreach(_d IN LISTS _dirs)
  if(IS_DIRECTORY "${_d}")
    get_filename_component(_name "${_d}" NAME)
    if(NOT _name IN_LIST ARCMAS_FLOORS)
      list(APPEND _violations "engine/src/${_name}: a folder that is not a floor: place it in ARCMAS_FLOORS (cmake/check_floors.cmake) and ARCHITECTURE.md")
    endif()
  endif()
endforeach()

file(GLOB_RECURSE _sdk "${ARCMAS_SOURCE_DIR}/engine/include/*.h" "${ARCMAS_SOURCE_DIR}/engine/include/*.hpp")
foreach(_f IN LISTS _sdk)
  _check_file("${_f}" -1 "the public SDK")
endforeach()

list(LENGTH _violations _count)
if(_count GREATER 0)
  string(JOIN "\n" _text ${_violations})
  message(FATAL_ERROR "${_count} include(s) climb the engine's floors:\n${_text}")
endif()
if(ARCMAS_FLOORS_STAMP)
  file(WRITE "${ARCMAS_FLOORS_STAMP}" "floors ok\n")
endif()

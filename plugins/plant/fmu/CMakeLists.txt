# The fmu plant: an FMU (FMI 2.0 or 3.0) as the plant. libzip unpacks the
# archive, pugixml reads its modelDescription.xml, dlopen loads its binary.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ARCMAS_LIBZIP REQUIRED IMPORTED_TARGET GLOBAL libzip)
pkg_check_modules(ARCMAS_PUGIXML REQUIRED IMPORTED_TARGET GLOBAL pugixml)

arcmas_builtin_plugin(fmu
  SOURCES fmu_plant.cpp fmu_archive.cpp model_description.cpp fmu_instance.cpp
  SCHEMA fmu.schema.json
  LIBRARIES PkgConfig::ARCMAS_LIBZIP PkgConfig::ARCMAS_PUGIXML ${CMAKE_DL_LIBS}
  TESTS tests/test_fmu.cpp)

# ---- test FMUs, built from test_fmus/ and zipped during the build ----------
# Each is a shared object named after its modelIdentifier under
# binaries/<platform>/, beside its modelDescription.xml, zipped into
# ${ARCMAS_TEST_FMU_DIR}/<name>.fmu. No binary is committed.
set(ARCMAS_TEST_FMU_DIR "${PROJECT_BINARY_DIR}/test_fmus" CACHE INTERNAL "Where the build puts the test FMUs")
set(_stage_root "${CMAKE_CURRENT_BINARY_DIR}/fmu_stage")
set(_src "${CMAKE_CURRENT_SOURCE_DIR}/test_fmus")
set(_fmus)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set(_platform2 linux64)
  set(_platform3 x86_64-linux)
else()
  set(_platform2 aarch64-linux)
  set(_platform3 aarch64-linux)
endif()

# fmu_test_archive(<name> MODEL <file.c> XML <template> [FMI 3] [GUID <g>]
#                  [XML_GUID <g>] [DEFINES <d>...] [NO_BINARY] [NO_XML])
function(fmu_test_archive name)
  cmake_parse_arguments(A "NO_BINARY;NO_XML" "MODEL;XML;FMI;GUID;XML_GUID" "DEFINES" ${ARGN})
  if(NOT A_FMI)
    set(A_FMI 2)
  endif()
  if(NOT A_GUID)
    set(A_GUID "{arcmas-test-${name}}")
  endif()
  if(NOT A_XML_GUID)
    set(A_XML_GUID "${A_GUID}")
  endif()
  set(_stage "${_stage_root}/${name}")
  set(_platform ${_platform${A_FMI}})
  set(MODEL_ID "${name}")
  set(GUID "${A_XML_GUID}")
  set(_parts)
  if(NOT A_NO_XML)
    configure_file("${_src}/${A_XML}" "${_stage}/modelDescription.xml" @ONLY)
    list(APPEND _parts modelDescription.xml)
  endif()
  set(_deps)
  if(NOT A_NO_BINARY)
    set(_target fmu_test_binary_${name})
    add_library(${_target} MODULE "${_src}/${A_MODEL}")
    target_include_directories(${_target} PRIVATE "${_src}" "${CMAKE_CURRENT_SOURCE_DIR}")
    target_compile_definitions(${_target} PRIVATE "MODEL_GUID=\"${A_GUID}\"" ${A_DEFINES})
    if(A_FMI STREQUAL "3")
      target_compile_definitions(${_target} PRIVATE FMI3)
    endif()
    target_link_libraries(${_target} PRIVATE m)
    set_target_properties(${_target} PROPERTIES PREFIX "" OUTPUT_NAME "${name}" C_VISIBILITY_PRESET hidden
                          LIBRARY_OUTPUT_DIRECTORY "${_stage}/binaries/${_platform}")
    list(APPEND _parts binaries)
    set(_deps ${_target})
  endif()
  set(_out "${ARCMAS_TEST_FMU_DIR}/${name}.fmu")
  add_custom_command(OUTPUT "${_out}"
    COMMAND ${CMAKE_COMMAND} -E make_directory "${ARCMAS_TEST_FMU_DIR}"
    COMMAND ${CMAKE_COMMAND} -E rm -f "${_out}"
    COMMAND ${CMAKE_COMMAND} -E chdir "${_stage}" ${CMAKE_COMMAND} -E tar cf "${_out}" --format=zip ${_parts}
    DEPENDS ${_deps} "${_stage}/modelDescription.xml"
    COMMENT "Zipping the test FMU ${name}.fmu" VERBATIM)
  set(_fmus ${_fmus} "${_out}" PARENT_SCOPE)
endfunction()

fmu_test_archive(barn_me2 MODEL barn.c XML barn_me2.xml.in)
fmu_test_archive(barn_cs2 MODEL barn.c XML barn_cs2.xml.in DEFINES BARN_CS)
fmu_test_archive(barn_me3 MODEL barn.c XML barn_me3.xml.in FMI 3)
fmu_test_archive(bouncing_ball MODEL bouncing_ball.c XML bouncing_ball.xml.in)
fmu_test_archive(staircase MODEL staircase.c XML staircase.xml.in)
fmu_test_archive(stiff MODEL stiff.c XML stiff.xml.in)
# The broken ones, each refused with its own error.
fmu_test_archive(bad_missing_function MODEL barn.c XML barn_me2.xml.in DEFINES OMIT_GET_DERIVATIVES)
fmu_test_archive(bad_guid MODEL barn.c XML barn_me2.xml.in XML_GUID "{not-the-binary-s-guid}")
fmu_test_archive(bad_nan MODEL barn.c XML barn_me2.xml.in DEFINES NAN_DERIVATIVE)
fmu_test_archive(bad_no_binary XML barn_me2.xml.in NO_BINARY)

# No modelDescription.xml: the barn's binary alone.
set(_out "${ARCMAS_TEST_FMU_DIR}/bad_no_xml.fmu")
add_custom_command(OUTPUT "${_out}"
  COMMAND ${CMAKE_COMMAND} -E rm -f "${_out}"
  COMMAND ${CMAKE_COMMAND} -E chdir "${_stage_root}/barn_me2" ${CMAKE_COMMAND} -E tar cf "${_out}" --format=zip binaries
  DEPENDS fmu_test_binary_barn_me2 VERBATIM)
list(APPEND _fmus "${_out}")
# Malformed XML beside a good binary.
file(MAKE_DIRECTORY "${_stage_root}/bad_malformed")
configure_file("${_src}/malformed.xml" "${_stage_root}/bad_malformed/modelDescription.xml" COPYONLY)
set(_out "${ARCMAS_TEST_FMU_DIR}/bad_malformed.fmu")
add_custom_command(OUTPUT "${_out}"
  COMMAND ${CMAKE_COMMAND} -E rm -f "${_out}"
  COMMAND ${CMAKE_COMMAND} -E chdir "${_stage_root}/bad_malformed" ${CMAKE_COMMAND} -E tar cf "${_out}" --format=zip modelDescription.xml
  DEPENDS "${_stage_root}/bad_malformed/modelDescription.xml" VERBATIM)
list(APPEND _fmus "${_out}")
# Not a zip at all.
set(_out "${ARCMAS_TEST_FMU_DIR}/bad_not_a_zip.fmu")
add_custom_command(OUTPUT "${_out}"
  COMMAND ${CMAKE_COMMAND} -E copy "${_src}/not_a_zip.fmu.txt" "${_out}"
  DEPENDS "${_src}/not_a_zip.fmu.txt" VERBATIM)
list(APPEND _fmus "${_out}")
# A path-traversal entry and a zip bomb, which only a zip writer of our own makes.
add_executable(fmu_hostile_zip "${_src}/hostile_zip.cpp")
target_link_libraries(fmu_hostile_zip PRIVATE PkgConfig::ARCMAS_LIBZIP)
set(_out "${ARCMAS_TEST_FMU_DIR}/bad_traversal.fmu")
add_custom_command(OUTPUT "${_out}"
  COMMAND fmu_hostile_zip "${_out}" "modelDescription.xml=${_stage_root}/barn_me2/modelDescription.xml"
          "../escaped.txt=${_src}/not_a_zip.fmu.txt"
  DEPENDS fmu_hostile_zip "${_stage_root}/barn_me2/modelDescription.xml" VERBATIM)
list(APPEND _fmus "${_out}")
set(_out "${ARCMAS_TEST_FMU_DIR}/bad_bomb.fmu")
add_custom_command(OUTPUT "${_out}"
  COMMAND fmu_hostile_zip "${_out}" "modelDescription.xml=${_stage_root}/barn_me2/modelDescription.xml"
          "resources/zeros.bin=@zeros:8388608"
  DEPENDS fmu_hostile_zip "${_stage_root}/barn_me2/modelDescription.xml" VERBATIM)
list(APPEND _fmus "${_out}")

add_custom_target(fmu_test_archives ALL DEPENDS ${_fmus})
# The main build makes them too: the guide's example runs the barn's FMU.
add_dependencies(arcmas_programs fmu_test_archives)
if(TARGET test_plugin_fmu)
  add_dependencies(test_plugin_fmu fmu_test_archives)
  target_compile_definitions(test_plugin_fmu PRIVATE ARCMAS_TEST_FMU_DIR="${ARCMAS_TEST_FMU_DIR}")
endif()

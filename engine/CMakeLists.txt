# The public SDK: headers only (the C ABI, time, units and the C++ plugin SDK).
add_library(arcmas_sdk INTERFACE)
add_library(arcmas::sdk ALIAS arcmas_sdk)
# Exported as arcmas::sdk too, so plugins use one name in and out of tree.
set_target_properties(arcmas_sdk PROPERTIES EXPORT_NAME sdk)
target_include_directories(arcmas_sdk INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(arcmas_sdk INTERFACE nlohmann_json::nlohmann_json)
target_compile_features(arcmas_sdk INTERFACE cxx_std_20)

# The engine: configuration, loader, scheduler, integrators, recorder, metrics.
file(GLOB_RECURSE ARCMAS_ENGINE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
list(FILTER ARCMAS_ENGINE_SOURCES EXCLUDE REGEX "/src/codec/")

# Plain and compressed output files, written and read: the engine links it
# (no plugin does; the engine reads a cassette for the replay backend).
file(GLOB ARCMAS_CODEC_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/codec/*.cpp")
add_library(arcmas_codec STATIC ${ARCMAS_CODEC_SOURCES})
set_target_properties(arcmas_codec PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(arcmas_codec PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(arcmas_codec PUBLIC ZLIB::ZLIB PkgConfig::ZSTD)
target_compile_features(arcmas_codec PUBLIC cxx_std_20)

add_library(arcmas_engine STATIC ${ARCMAS_ENGINE_SOURCES})
# No include climbs the floors (cmake/check_floors.cmake, ARCHITECTURE.md):
# checked before the engine compiles, again whenever a source changes.
file(GLOB_RECURSE ARCMAS_FLOOR_INPUTS CONFIGURE_DEPENDS
     "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp" "${CMAKE_CURRENT_SOURCE_DIR}/src/*.hpp"
     "${CMAKE_CURRENT_SOURCE_DIR}/include/*.h" "${CMAKE_CURRENT_SOURCE_DIR}/include/*.hpp")
add_custom_command(OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/floors.stamp"
  COMMAND "${CMAKE_COMMAND}" "-DARCMAS_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
          "-DARCMAS_FLOORS_STAMP=${CMAKE_CURRENT_BINARY_DIR}/floors.stamp"
          -P "${PROJECT_SOURCE_DIR}/cmake/check_floors.cmake"
  DEPENDS ${ARCMAS_FLOOR_INPUTS} "${PROJECT_SOURCE_DIR}/cmake/check_floors.cmake"
  COMMENT "Checking that no include climbs the engine's floors" VERBATIM)
add_custom_target(arcmas_floors DEPENDS "${CMAKE_CURRENT_BINARY_DIR}/floors.stamp")
add_dependencies(arcmas_engine arcmas_floors)
target_include_directories(arcmas_engine PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(arcmas_engine
  PUBLIC arcmas_sdk arcmas_codec
  PRIVATE yaml-cpp valijson fmt::fmt spdlog::spdlog Eigen3::Eigen
          SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::nvecserial
          SUNDIALS::sunmatrixdense SUNDIALS::sunlinsoldense
          ${CMAKE_DL_LIBS} Threads::Threads)
# The paths and the version are compiled into base/build_info.cpp alone.
set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/src/base/build_info.cpp" PROPERTIES COMPILE_DEFINITIONS
  "ARCMAS_VERSION=\"${PROJECT_VERSION}\";\
ARCMAS_BUILD_PLUGIN_DIR=\"${ARCMAS_BUILD_PLUGIN_DIR}\";\
ARCMAS_INSTALL_PLUGIN_DIR=\"${CMAKE_INSTALL_PREFIX}/${ARCMAS_INSTALL_PLUGIN_DIR}\";\
ARCMAS_PLUGIN_DIR_FROM_BIN=\"${ARCMAS_PLUGIN_DIR_FROM_BIN}\";\
ARCMAS_SOURCE_SCHEMA_DIR=\"${PROJECT_SOURCE_DIR}/schemas\";\
ARCMAS_INSTALL_SCHEMA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/arcmas/schemas\";\
ARCMAS_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}/tools\";\
ARCMAS_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/arcmas\";\
ARCMAS_DATA_DIR_FROM_BIN=\"${ARCMAS_DATA_DIR_FROM_BIN}\"")

# Install the SDK as a CMake package: find_package(arcmas) + arcmas_add_plugin().
# It is the component "sdk", so that plugin authors (and the out-of-tree test)
# can install just the headers and CMake files with
#   cmake --install <build> --component sdk
# without building anything else first.
install(DIRECTORY include/arcmas DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT sdk)
install(TARGETS arcmas_sdk EXPORT arcmasTargets COMPONENT sdk)
install(EXPORT arcmasTargets NAMESPACE arcmas:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/arcmas
        COMPONENT sdk)
include(CMakePackageConfigHelpers)
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/arcmasConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/arcmasConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/arcmas)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/arcmasConfigVersion.cmake"
  COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/arcmasConfig.cmake"
              "${CMAKE_CURRENT_BINARY_DIR}/arcmasConfigVersion.cmake"
              "${PROJECT_SOURCE_DIR}/cmake/ArcmasPlugin.cmake"
              "${PROJECT_SOURCE_DIR}/cmake/plugin.map"
              "${PROJECT_SOURCE_DIR}/cmake/plugin_schema.hpp.in"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/arcmas COMPONENT sdk)

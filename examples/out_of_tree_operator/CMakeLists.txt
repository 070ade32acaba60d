# An operator plugin built outside the arcmas source tree, against an
# installed arcmas SDK. See README.md.
cmake_minimum_required(VERSION 3.25)
project(deadband_operator VERSION 1.0.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Provides the arcmas::sdk target (headers only) and arcmas_add_plugin().
find_package(arcmas 0.1 REQUIRED)

# Builds deadband.so: hidden visibility, only `arcmas_plugin_entry` exported,
# and the schema embedded as `deadband_param_schema` in "deadband_schema.hpp".
arcmas_add_plugin(deadband KIND operator
  SOURCES deadband.cpp
  SCHEMA deadband.schema.json)

# `cmake --install` puts it next to the engine's own plugins (lib/arcmas/plugins
# under the chosen prefix); the installed engine finds it there by name.
include(GNUInstallDirs)
install(TARGETS deadband LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/arcmas/plugins)

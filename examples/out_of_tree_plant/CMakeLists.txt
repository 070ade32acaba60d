# A plant plugin built outside the arcmas source tree, against an installed
# arcmas SDK, and a scenario that runs it with the shipped pi, rule and llm
# operators. See README.md.
cmake_minimum_required(VERSION 3.25)
project(mixing_tank_plant VERSION 1.0.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(arcmas 0.1 REQUIRED)

arcmas_add_plugin(mixing_tank KIND plant
  SOURCES mixing_tank.cpp
  SCHEMA mixing_tank.schema.json)

# Next to the engine's own plugins, where an installed arcmas finds it by name.
include(GNUInstallDirs)
install(TARGETS mixing_tank LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/arcmas/plugins)

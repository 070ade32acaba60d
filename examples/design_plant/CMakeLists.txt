# A two-input, two-output plant plugin built outside the arcmas source tree,
# against an installed arcmas SDK: the plant of the design walk-through
# (docs/design-walkthrough.md). See README.md.
cmake_minimum_required(VERSION 3.25)
project(blend_tank_plant VERSION 1.0.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_package(arcmas 0.1 REQUIRED)

arcmas_add_plugin(blend_tank KIND plant
  SOURCES blend_tank.cpp
  SCHEMA blend_tank.schema.json)

include(GNUInstallDirs)
install(TARGETS blend_tank LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/arcmas/plugins)

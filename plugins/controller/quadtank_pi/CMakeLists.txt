# The PI block is shared with the "pi" operator, so this controller and the
# pi agents + selector_chain build run the same arithmetic.
arcmas_builtin_plugin(quadtank_pi
  SOURCES quadtank_pi.cpp
  SCHEMA quadtank_pi.schema.json
  INCLUDES "${CMAKE_CURRENT_SOURCE_DIR}/../../operator/pi"
  TESTS tests/test_quadtank_pi.cpp)

arcmas_builtin_plugin(quadtank
  SOURCES quadtank.cpp
  SCHEMA quadtank.schema.json
  TESTS tests/test_quadtank.cpp tests/test_quadtank_linear.cpp)

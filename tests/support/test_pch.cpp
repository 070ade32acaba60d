// Compiles tests/support/test_pch.hpp once; the test executables reuse it.

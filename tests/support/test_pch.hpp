// The headers most tests include, precompiled once for all test executables
// (ARCMAS_TEST_PCH, cmake/ArcmasTests.cmake). Each test still includes what
// it uses; a build with -DARCMAS_TEST_PCH=OFF checks that it does.
#include <catch2/catch.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

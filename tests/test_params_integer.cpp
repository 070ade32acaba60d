// sdk::Params::integer: whole numbers within bounds, with the key and the
// offending value in the error.
#include <catch2/catch.hpp>

#include <cstdint>
#include <limits>
#include <string>

#include "arcmas/params.hpp"

using nlohmann::json;
namespace sdk = arcmas::sdk;

namespace {

/** The message of the ParamError that reading @p value throws ("" if none). */
std::string error_of(const json& value, std::int64_t min, std::int64_t max) {
  const sdk::Params p(json{{"n", value}}, "opts");
  try {
    (void)p.integer("n", 0, min, max);
  } catch (const sdk::ParamError& e) {
    CHECK(e.key() == "opts.n");
    return e.what();
  }
  return "";
}

constexpr auto kLowest = std::numeric_limits<std::int64_t>::min();
constexpr auto kHighest = std::numeric_limits<std::int64_t>::max();

}  // namespace

TEST_CASE("integer reads whole numbers and falls back when the key is absent", "[params][integer]") {
  const sdk::Params p(json{{"a", 12}, {"b", 3.0}, {"c", -7}, {"big", kHighest}, {"small", kLowest}});
  CHECK(p.integer("a", 0) == 12);
  CHECK(p.integer("b", 0) == 3);
  CHECK(p.integer("c", 0) == -7);
  CHECK(p.integer("big", 0) == kHighest);
  CHECK(p.integer("small", 0) == kLowest);
  CHECK(p.integer("absent", 42) == 42);
  // The fallback is the caller's choice; the bounds apply to given values.
  CHECK(p.integer("absent", -1, 0, 10) == -1);
  CHECK(p.integer("a", 0, 12, 12) == 12);
}

TEST_CASE("integer names the bounds it enforces", "[params][integer]") {
  CHECK(error_of(1, 2, kHighest) == "expected a whole number >= 2, got 1");
  CHECK(error_of(11, kLowest, 10) == "expected a whole number <= 10, got 11");
  CHECK(error_of(101, 0, 100) == "expected a whole number between 0 and 100, got 101");
  CHECK(error_of(-1, 0, 100) == "expected a whole number between 0 and 100, got -1");
  CHECK(error_of(2.5, 0, 100) == "expected a whole number between 0 and 100, got 2.5");
  CHECK(error_of(2.5, kLowest, kHighest) == "expected a whole number, got 2.5");
  CHECK(error_of("3", 0, 100) == "expected a number, got \"3\"");
}

TEST_CASE("integer refuses values outside the 64-bit range instead of wrapping", "[params][integer]") {
  CHECK(error_of(std::numeric_limits<std::uint64_t>::max(), 0, kHighest) ==
        "expected a whole number >= 0, got 18446744073709551615");
  CHECK(error_of(1e19, kLowest, kHighest) == "expected a whole number, got 1e+19");
  CHECK(error_of(-1e19, kLowest, kHighest) == "expected a whole number, got -1e+19");
  CHECK(error_of(std::numeric_limits<double>::infinity(), kLowest, kHighest) != "");
}

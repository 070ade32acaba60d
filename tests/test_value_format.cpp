// sdk::ValueFormat (arcmas/toolkit/value_format.hpp) writes the text
// fmt::format writes, its direct paths included, and sdk::append_quoted_json
// (arcmas/toolkit/dumped_json.hpp) the text dump() writes.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "arcmas/toolkit/dumped_json.hpp"
#include "arcmas/toolkit/value_format.hpp"

using arcmas::sdk::ValueFormat;

namespace {

std::string through(const ValueFormat& f, double v) {
  std::string out = "<";  // appended to, not replaced
  f.append(out, v);
  return out;
}

/** The values a direct path must write as {fmt} does: ties at every
 *  precision (k/8, k/1024), decimal steps, signed zeros, extremes and
 *  random values over many magnitudes. */
std::vector<double> hard_values() {
  std::vector<double> vs = {0.0,  -0.0, 0.5,    -0.5,   1.5,     2.5,    0.125, 0.375, 1e300, -1e300,
                            1e-300, 5e-324, 1.7976931348623157e308, 123456789.987654321, -2.675, 1.005};
  for (int k = -4000; k <= 4000; ++k) {
    vs.push_back(k / 8.0);
    vs.push_back(k / 1024.0);
    vs.push_back(k * 0.001);
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) vs.push_back(std::ldexp(u(rng), static_cast<int>(rng() % 120) - 60));
  return vs;
}

}  // namespace

TEST_CASE("ValueFormat: fixed forms write fmt's digits, rounding and signs included") {
  const auto vs = hard_values();
  for (const std::string spec : {"{:.0f}", "{:.1f}", "{:.2f}", "{:.3f}", "{:.4f}", "{:+.2f}", "{:+.3f}", "{:.17f}"}) {
    const ValueFormat f(spec);
    std::size_t differing = 0;
    for (double v : vs)
      if (through(f, v) != "<" + fmt::format(fmt::runtime(spec), v)) ++differing;
    INFO(spec);
    CHECK(differing == 0);
  }
}

TEST_CASE("ValueFormat: every other form, and NaN and infinities, are fmt's own") {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  for (const std::string spec : {"{}", "{:.3g}", "{:>8.2f}", "{:e}", "{:.05f}", "{:.18f}", "{:+.2f}", "{:.1f}"})
    for (double v : {nan, -nan, inf, -inf, 0.1, -7.25, 1e21}) {
      INFO(spec << " " << v);
      CHECK(through(ValueFormat(spec), v) == "<" + fmt::format(fmt::runtime(spec), v));
    }
  // The plain form of the other kinds.
  std::string out;
  ValueFormat().append(out, std::int64_t{-42});
  ValueFormat().append(out, std::string("ppm"));
  ValueFormat().append(out, true);
  ValueFormat().append(out, false);
  ValueFormat("{:>5}").append(out, std::int64_t{7});
  ValueFormat("{:>5}").append(out, std::string("ab"));
  CHECK(out == "-42ppmtruefalse    7   ab");
  CHECK(ValueFormat("{:.2f}").text() == "{:.2f}");
}

TEST_CASE("append_quoted_json writes what dump() writes") {
  std::vector<std::string> texts = {"", "plain", "a \"quoted\" \\ back", "tab\tnew\nline\rcr\bf\f",
                                    std::string("nul\0x\x01\x1f\x7f", 9), "caf\xc3\xa9 \xe2\x82\xac 40 \xc2\xb0""C"};
  for (int c = 0; c < 0x80; ++c) texts.push_back(std::string(3, static_cast<char>(c)));
  for (const auto& s : texts) {
    std::string out = "[";
    arcmas::sdk::append_quoted_json(out, s);
    CHECK(out == "[" + nlohmann::json(s).dump());
    CHECK(arcmas::sdk::quoted_json(s) == nlohmann::json(s).dump());
  }
  std::string out;
  CHECK_THROWS_AS(arcmas::sdk::append_quoted_json(out, "bad \xff byte"), nlohmann::json::type_error);
}

TEST_CASE("append_dumped_number writes what dump() writes, whole numbers included") {
  std::vector<double> vs = hard_values();
  // Whole numbers on both sides of 1e15, where dump() turns to exponents,
  // and of 2^53, where doubles stop being every integer.
  for (double edge : {1e15, 9007199254740992.0, 1e16, 1.0})
    for (int k = -2000; k <= 2000; ++k) {
      vs.push_back(edge + k);
      vs.push_back(-(edge + k));
    }
  std::mt19937_64 g(11);
  for (int i = 0; i < 200000; ++i) {
    const int digits = 1 + static_cast<int>(g() % 17);
    const double m = std::pow(10.0, digits);
    vs.push_back(std::trunc(std::ldexp(static_cast<double>(g() >> 11), -53) * m) * (g() & 1 ? 1 : -1));
  }
  for (double v : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(), -0.0})
    vs.push_back(v);
  std::size_t whole = 0;
  for (double v : vs) {
    std::string out = "<";
    arcmas::sdk::append_dumped_number(out, v);
    INFO(v);
    REQUIRE(out == "<" + nlohmann::json(v).dump());
    if (std::isfinite(v) && v == std::trunc(v) && std::fabs(v) < 1e15) ++whole;
  }
  CHECK(whole > 150000);  // the whole-number path was taken, and often
}

#include "plant/noise.hpp"

#include <cmath>

namespace arcmas {

std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

std::uint64_t signal_key(std::string_view name) {
  std::uint64_t h = 0xCBF29CE484222325ull;
  for (unsigned char c : name) {
    h ^= c;
    h *= 0x100000001B3ull;
  }
  return h;
}

namespace {
// A uniform double in (0, 1]: 53 random bits, never zero (log stays finite).
double unit_interval(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 1.0) * 0x1.0p-53;
}
}  // namespace

double gaussian(std::uint64_t seed, std::uint64_t key, SimTime t_us) {
  const std::uint64_t base = mix64(mix64(seed) ^ key) ^ static_cast<std::uint64_t>(t_us);
  const double u1 = unit_interval(mix64(base));
  const double u2 = unit_interval(mix64(base ^ 0xD1B54A32D192ED03ull));
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

}  // namespace arcmas

#include "campaign/seed_list.hpp"

#include <algorithm>
#include <charconv>
#include <limits>

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

namespace {

// The schema's integers are signed 64-bit.
constexpr auto kLargest = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
constexpr std::size_t kMostSeeds = 10000;

std::uint64_t whole_number(const std::string& list, const std::string& piece) {
  const auto bad = [&](const std::string& why) {
    return ConfigError(fmt::format("--seeds '{}': {}; expected seeds from 0 to {} as N, N-M or a comma list of them",
                                   list, why, kLargest));
  };
  if (piece.empty()) throw bad("an empty item");
  if (!std::all_of(piece.begin(), piece.end(), [](char c) { return c >= '0' && c <= '9'; }))
    throw bad(fmt::format("'{}' is not a whole number", piece.size() > 40 ? piece.substr(0, 40) + "..." : piece));
  std::uint64_t v = 0;
  auto [end, ec] = std::from_chars(piece.data(), piece.data() + piece.size(), v);
  if (ec != std::errc() || end != piece.data() + piece.size() || v > kLargest)
    throw bad(fmt::format("{} is too large", piece.size() > 40 ? piece.substr(0, 40) + "..." : piece));
  return v;
}

}  // namespace

std::vector<std::uint64_t> parse_seed_list(const std::string& text) {
  std::vector<std::uint64_t> seeds;
  const auto add = [&](std::uint64_t s) {
    if (std::find(seeds.begin(), seeds.end(), s) == seeds.end()) seeds.push_back(s);
    if (seeds.size() > kMostSeeds)
      throw ConfigError(fmt::format("--seeds '{}': more than {} seeds", text, kMostSeeds));
  };
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string piece = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t dash = piece.find('-');
    if (dash == std::string::npos) {
      add(whole_number(text, piece));
    } else {
      const std::uint64_t lo = whole_number(text, piece.substr(0, dash));
      const std::uint64_t hi = whole_number(text, piece.substr(dash + 1));
      if (hi < lo) throw ConfigError(fmt::format("--seeds '{}': the range {} runs backwards", text, piece));
      if (hi - lo >= kMostSeeds)
        throw ConfigError(fmt::format("--seeds '{}': more than {} seeds", text, kMostSeeds));
      for (std::uint64_t s = lo;; ++s) {
        add(s);
        if (s == hi) break;
      }
    }
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return seeds;
}

}  // namespace arcmas

#include "run/clock_text.hpp"

#include <fmt/format.h>

namespace arcmas {

std::string clock_text(double seconds) {
  const auto t = static_cast<long long>(seconds + 0.5);
  return t >= 3600 ? fmt::format("{}:{:02}:{:02}", t / 3600, t / 60 % 60, t % 60)
                   : fmt::format("{}:{:02}", t / 60, t % 60);
}

std::string eta_text(double elapsed_s, double done) {
  if (!(done > 0) || !(elapsed_s >= 0)) return "ETA --:--";
  if (done >= 1) return "ETA 0:00";
  return "ETA " + clock_text(elapsed_s * (1 - done) / done);
}

}  // namespace arcmas

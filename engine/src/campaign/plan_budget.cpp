#include "campaign/plan_budget.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "base/errors.hpp"

namespace arcmas {

namespace {

// @p text with "{key}" and "{value}" replaced.
std::string filled(std::string text, const std::string& key, const std::string& value) {
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"{key}", key}, {"{value}", value}})
    for (auto at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
      text.replace(at, from.size(), to);
  return text;
}

}  // namespace

void PlanBudget::add(const Budget& each, std::size_t runs) {
  const double n = static_cast<double>(runs);
  total_ += Budget{each.samples * n, each.llm_calls * n, each.bytes * n};
  runs_ += runs;
}

std::string PlanBudget::summary() const {
  return fmt::format("{} run{}: {} samples, {} LLM calls, about {} written", runs_, runs_ == 1 ? "" : "s",
                     count_text(total_.samples), count_text(total_.llm_calls), bytes_text(total_.bytes));
}

void PlanBudget::check(const Document& doc, const std::string& pointer, const Budget& limit,
                       const std::string& raise) const {
  auto fail = [&](const std::string& what, const std::string& limit_text, const std::string& key,
                  const std::string& value) {
    throw ConfigError(locate(doc.map, pointer,
                             fmt::format("the plan's {} runs would {} (limit {} per plan); {}", runs_, what, limit_text,
                                         filled(raise, key, value))));
  };
  if (total_.bytes > limit.bytes) {
    std::string value = bytes_text(limit_above(total_.bytes));
    value.erase(std::remove(value.begin(), value.end(), ' '), value.end());
    fail("write about " + bytes_text(total_.bytes), bytes_text(limit.bytes), "plan_bytes", value);
  }
  if (total_.llm_calls > limit.llm_calls)
    fail("make about " + count_text(total_.llm_calls) + " LLM calls", count_text(limit.llm_calls), "plan_llm_calls",
         count_text(limit_above(total_.llm_calls)));
  if (total_.samples > limit.samples)
    fail("take " + count_text(total_.samples) + " samples", count_text(limit.samples), "plan_samples",
         count_text(limit_above(total_.samples)));
}

}  // namespace arcmas

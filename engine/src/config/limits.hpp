// What a run and a plan of runs may cost before they start (the `limits`
// key of a scenario and of a campaign), and the figures they are held to:
// samples, LLM calls and bytes written. The defaults are written here
// only; the schemas describe them in words.
#pragma once

#include <string>

#include "config/document.hpp"

namespace arcmas {

/** Samples, LLM calls and bytes: what a run or a plan costs (an estimate)
 *  or may cost (a limit). Doubles, because the figures of a bad input
 *  (1e12 s at 1 us) exceed any integer type before they are refused. */
struct Budget {
  double samples{0};
  double llm_calls{0};
  double bytes{0};
  Budget& operator+=(const Budget& o) {
    samples += o.samples;
    llm_calls += o.llm_calls;
    bytes += o.bytes;
    return *this;
  }
};

/** The limits of one run (limits.run_*) and of one plan (limits.plan_*:
 *  a sweep's campaign or a compare's runs together). */
struct Limits {
  // 1e8 samples: three years on a 1 s grid, minutes to an hour of a core;
  // 1e6 LLM calls: six agents every 60 s for four months; 5 GB. A shipped
  // run takes at most 172 800 samples and 7528 calls and writes 60 MB.
  Budget run{1e8, 1e6, 5e9};
  // Ten runs at each run limit. The example campaign (144 runs) takes
  // 5.3e6 samples and 7.2e5 calls and writes about 6 GB.
  Budget plan{1e9, 1e7, 5e10};
};

/** @p doc's limits at @p pointer ("/limits"), over the defaults; with
 *  @p plan_only, only the plan_* keys are allowed (a campaign's). A size
 *  is a number of bytes or a string such as "5 GB" or "512 MiB". ConfigError,
 *  located, on a value that is not a positive count or size. */
Limits read_limits(const Document& doc, const std::string& pointer, bool plan_only = false);

/** A value a limit could be raised to for @p estimate: half as much
 *  again, rounded up to two digits. */
double limit_above(double estimate);

/** A byte count as people read it: "58 MB", "2.3 TB" (powers of 1000). */
std::string bytes_text(double bytes);
/** A count: whole below ten million ("37000"), else "5e+11". */
std::string count_text(double count);

}  // namespace arcmas

// `arcmas design generate`: architectures from a design spec
// (schemas/design.schema.json). The spec names a scenario's plant, an
// operating point, the MVs and the constraints the agents defend; the
// generator analyses the plant there (design/plant_analysis.hpp), pairs each
// constraint with an MV (the spec's, or the one with the largest relative
// gain on its CV), tunes each pair by SIMC and builds one selector chain per
// MV:
//   selector  a lower limit on a CV its MV raises pushes the MV up: MAX;
//             a lower limit on a CV its MV lowers: MIN; an upper limit the
//             other way round (MIN where the MV raises the CV, MAX where it
//             lowers it)
//   order     the MV's first stage (init from a schedule, or direct for a
//             split-parallel MV), then the stages by priority, economics,
//             comfort, safety (the last stage wins, so safety overrides the
//             rest); one stage per priority and selector type, its agents
//             and the stages in the spec's order; last the clip to the
//             plant's range of the MV
// It writes three architectures: the validation swap (pi agents), Rule-MAS
// (rule agents) and B (llm agents, with prompt templates written beside).
// Every number written carries a comment saying where it came from.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace arcmas::design {

/** One file the generator writes, by its path relative to the output folder. */
struct GeneratedFile {
  std::string name;
  std::string text;
};

struct Generation {
  std::vector<GeneratedFile> files;
  std::vector<std::string> warnings;  ///< located lines, shown but not fatal
  std::string summary;                ///< the pairs, their tuning and the chains, for the terminal
};

/** The architectures of the spec at @p spec. ConfigError, located in the
 *  spec, on a bad spec: a key the schema refuses, an MV or a CV the plant
 *  lacks, an `at` name that is neither an input nor a disturbance, a direct
 *  MV with more than one constraint, a pair with no gain; one located at
 *  `at` when the plant gives no analysis there (a singular G(0), a step
 *  that never settles). A pairing on a negative relative gain is a warning. */
Generation generate_architectures(const std::filesystem::path& spec);

/** "max" or "min": the selector stage of an agent defending a lower
 *  (@p lower_limit) or an upper limit on a CV whose gain from its MV is
 *  @p Kp (nonzero). */
const char* selector_for(bool lower_limit, double Kp);

/** @p v rounded to @p digits significant digits, or to @p digits decimals
 *  (@p significant false): -0.172593 to 3 significant digits is -0.173,
 *  387.097 to 0 decimals 387. @p digits >= 1 for significant digits. */
double round_to(double v, int digits, bool significant);

/** Each constraint's priority class ("safety", "comfort", "economics") by
 *  its agent's name, from the spec at @p spec, validated as
 *  generate_architectures() validates it (ConfigError, located). For
 *  `design check --spec`. */
std::vector<std::pair<std::string, std::string>> spec_priorities(const std::filesystem::path& spec);

/** The files that generate_architectures() may write, relative to the output folder. */
const std::vector<std::string>& generated_file_names();

/** Write @p g into @p dir, created if absent. An existing non-empty @p dir is
 *  refused (ConfigError) unless @p force and it holds nothing but files
 *  this command writes, which are then replaced. */
void write_generation(const Generation& g, const std::filesystem::path& dir, bool force);

}  // namespace arcmas::design

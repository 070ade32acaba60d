// `arcmas resume RUN_DIR`: finish a run that was killed (its manifest still
// says "running") by deterministic re-execution. The run is executed again
// from t = 0 from its manifest; the LLM calls its cassette recorded are
// answered from the cassette, later ones by the live backends; every
// output is checked byte for byte against what is on disk, and only once
// every file has been reproduced are new lines appended (output/
// resume_gate.hpp). No plugin has to save or restore its state, so every
// plugin, old or new, can be resumed; the price is the time of the
// recorded part, which is recomputed (the plant and rule agents are cheap;
// LLM answers are not asked again). A torn last line is cut back to the
// last newline and the cut is recorded in the manifest's "resumes".
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "run/experiment.hpp"

namespace arcmas {

struct ResumeOutcome {
  RunStatus status{RunStatus::complete};
  std::filesystem::path dir;
  nlohmann::json metrics;
  std::string error;  // "resume refused: <file>:<line>:<col> (t = ...)..." when the prefix does not match
  std::vector<std::string> warnings;
  bool refused{false};  // nothing on disk was changed; the run is still "running"
};

/** Resume @p run_dir. Bad input (not a run directory, a manifest that does
 *  not say "running", a run another process is writing: RunLock's
 *  refusal) is RunStatus::bad_input. The run's lock is held from before
 *  its files are read until the resume ends. The sweep calls this for a
 *  run it finds "running". */
ResumeOutcome resume_run(const std::filesystem::path& run_dir, bool progress = false);

}  // namespace arcmas

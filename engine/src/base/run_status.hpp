// How a command's work ended, and the exit code each ending gives.
#pragma once

#include <optional>
#include <string_view>

#include "base/errors.hpp"

namespace arcmas {

/** How a run (or a command that drives runs) ended. */
enum class RunStatus {
  complete,
  failed,     // it started and failed (a plugin, the solver, SIGINT/SIGTERM)
  bad_input,  // a ConfigError: the files, the overrides or the plugins' params
};

inline ExitCode exit_code(RunStatus status) {
  switch (status) {
    case RunStatus::complete:
      return kComplete;
    case RunStatus::failed:
      return kRunFailed;
    case RunStatus::bad_input:
      return kBadInput;
  }
  return kRunFailed;
}

/** What a run directory's manifest says of it ("status"). A run is
 *  "running" from the moment its directory exists, and again while it is
 *  resumed; it ends "complete", "failed" (bad input found late, a plugin,
 *  the solver, a full disk) or "interrupted" (SIGINT or SIGTERM: its files
 *  end at whole lines, as a killed run's do, and it may be resumed). A run
 *  killed outright still says "running". */
enum class ManifestStatus { running,
                            complete,
                            failed,
                            interrupted };

inline const char* to_string(ManifestStatus s) {
  switch (s) {
    case ManifestStatus::running:
      return "running";
    case ManifestStatus::complete:
      return "complete";
    case ManifestStatus::failed:
      return "failed";
    case ManifestStatus::interrupted:
      return "interrupted";
  }
  return "failed";
}

inline std::optional<ManifestStatus> manifest_status(std::string_view text) {
  for (auto s : {ManifestStatus::running, ManifestStatus::complete, ManifestStatus::failed,
                 ManifestStatus::interrupted})
    if (text == to_string(s)) return s;
  return std::nullopt;
}

}  // namespace arcmas

// What `arcmas serve` shows, read from a folder of run directories and
// campaigns without writing into any of them: each run's status, progress
// and metrics so far, and the part of its trajectory that has been flushed.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace arcmas {

/** The runs (folders holding manifest.json) and campaigns (folders holding
 *  campaign.json) under @p root, at most a few levels down, symbolic links
 *  not followed: {"runs": [...], "campaigns": [...]}. A run: its path
 *  relative to @p root, scenario, architecture, seed, status, the time of
 *  its last flushed trajectory row (t_s), its duration, progress (0 to 1),
 *  elapsed wall time and an ETA while it runs, its metrics once written,
 *  and whether an LLM role used the `emulated` stand-in. A campaign: its
 *  path and how many of its runs are in each status. A manifest that
 *  cannot be read is listed with status "unreadable" and the reason. */
nlohmann::json index_runs(const std::filesystem::path& root);

/** @p relative, a path the client named, as a path inside @p root, or
 *  nullopt when it is absolute, has a ".." part, or resolves (through
 *  symbolic links) outside @p root. */
std::optional<std::filesystem::path> path_under(const std::filesystem::path& root, const std::string& relative);

/** A piece of a run's trajectory as text: whole lines from byte @p offset
 *  of its decoded text (0: with the header), at most about @p max_bytes. */
struct TrajectoryChunk {
  std::string text;       ///< whole lines only
  std::uint64_t next{0};  ///< the offset to ask for next
  bool at_end{false};     ///< nothing flushed beyond next (yet)
};

/** The chunk of @p run_dir's trajectory (plain or compressed) from
 *  @p offset; an empty chunk at the end of what is flushed. */
TrajectoryChunk read_trajectory_chunk(const std::filesystem::path& run_dir, std::uint64_t offset,
                                      std::size_t max_bytes);

/** The same for another line-written output of the run, named as in the
 *  run directory without a compression suffix (supervisor.jsonl,
 *  agents/<name>.jsonl); an empty chunk at the end when it is absent. */
TrajectoryChunk read_output_chunk(const std::filesystem::path& run_dir, const std::string& name,
                                  std::uint64_t offset, std::size_t max_bytes);

}  // namespace arcmas

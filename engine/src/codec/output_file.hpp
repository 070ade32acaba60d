// Finding and reading a run directory's output files whether they were
// written plain or compressed: "trajectory.csv" may be on disk as
// trajectory.csv, trajectory.csv.gz or trajectory.csv.zst. Every tool that
// reads a run directory goes through here.
#pragma once

#include <filesystem>
#include <string>

#include "codec/compression.hpp"

namespace arcmas {

/** The file that holds output @p name (e.g. "trajectory.csv") of @p dir,
 *  plain or compressed; empty when there is none. */
std::filesystem::path find_output(const std::filesystem::path& dir, const std::string& name);

/** @p rel without a compression suffix: "llm/calls.jsonl.gz" -> "llm/calls.jsonl". */
std::string output_name(const std::string& rel);

/** The whole lines of @p file, decoded by its suffix (see decode_text).
 *  std::runtime_error when the file cannot be read; ConfigError, naming the
 *  file and the byte, when its compressed data are damaged. */
DecodedText read_output(const std::filesystem::path& file);

/** Empty when @p d, read from @p file, ends as a finished writer leaves a
 *  file (DecodedText::ended); else one sentence, naming the file, on how it
 *  stops short: a compressed stream without its end, or bytes after the last
 *  whole line (a torn line). What a killed or failed run leaves, and damage
 *  in a complete run's file. */
std::string stops_short(const std::filesystem::path& file, const DecodedText& d);

/** read_output's text; "" for a file that does not exist. */
std::string read_output_text(const std::filesystem::path& file);

}  // namespace arcmas

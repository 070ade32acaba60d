// A run directory read back as the inputs of a new run: its manifest's
// resolved document, with the prompt templates the manifest carries written
// out again. `replay` and `resume` start from this; neither
// needs the original scenario or architecture files.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/document.hpp"

namespace arcmas {

struct RecordedRun {
  std::filesystem::path dir;
  nlohmann::json manifest;
  Document doc;           // the manifest's "config", validated, prompts pointing into prompt_dir
  nlohmann::json config;  // the manifest's "config" as recorded
  std::vector<std::string> overrides;
};

/** Read @p run_dir/manifest.json. ConfigError naming the manifest (and the
 *  line and column of a JSON syntax error, or the key) when it is not an
 *  arcmas manifest with a "config", or when a prompt it declares has no
 *  embedded text or a text whose hash is not the recorded one. The prompt
 *  templates are written to @p prompt_dir. */
RecordedRun read_recorded_run(const std::filesystem::path& run_dir, const std::filesystem::path& prompt_dir);

/** The plugins of @p now whose file hash differs from the one recorded for
 *  the same role in @p recorded (LLM backends left out when @p skip_llm),
 *  one sentence each. */
std::vector<std::string> changed_plugins(const nlohmann::json& recorded, const nlohmann::json& now, bool skip_llm);

/** A fresh private folder for the prompt templates, removed with the object. */
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& tag);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace arcmas

// The prompt templates an architecture declares in its top-level `prompts:`
// map (name -> file). The host reads each file once, before any plugin is
// created, hands the texts to the plugins in their create() context and
// records a hash of each in the manifest.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/document.hpp"

namespace arcmas {

struct PromptFile {
  std::string name;
  std::string declared;        // the path as written in the YAML (or the --set)
  std::filesystem::path path;  // where it was read
  std::string text;
  std::string sha256;  // of the file's bytes
};

class PromptFiles {
 public:
  PromptFiles() = default;

  /** Read every file of @p doc's `prompts` map. A path is relative to the
   *  folder of the YAML file that declares it, or to the current directory
   *  when a --set gives it. ConfigError, located at the declaring entry, for
   *  a file that cannot be read or is not UTF-8 text. */
  static PromptFiles load(const Document& doc);

  bool empty() const { return files_.empty(); }
  const std::vector<PromptFile>& files() const { return files_; }
  /** {name: {"file": <path read>, "text": <contents>}}: the `prompts` entry
   *  of a plugin's create() context. */
  const nlohmann::json& context() const { return context_; }
  /** [{"name", "file" (as declared), "sha256", "text"}] for the manifest:
   *  the text makes the run directory enough to replay the run. */
  nlohmann::json manifest() const;

 private:
  std::vector<PromptFile> files_;
  nlohmann::json context_ = nlohmann::json::object();
};

}  // namespace arcmas

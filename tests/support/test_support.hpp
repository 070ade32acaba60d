// Helpers shared by the engine and end-to-end tests.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace arcmas::test {

/** The repository root and build tree, as CMake configured them. */
std::filesystem::path source_dir();
std::filesystem::path binary_dir();
/** The arcmas CLI built with this tree. */
std::filesystem::path cli_path();

struct CommandResult {
  int exit_code{-1};
  std::string output;  // stdout and stderr together
};

/** Run a shell command line, capturing its output and exit code. */
CommandResult run_command(const std::string& command_line);

/** A fresh, empty directory under the build tree, removed on destruction. */
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

std::string read_file(const std::filesystem::path& p);
void write_file(const std::filesystem::path& p, const std::string& text);

}  // namespace arcmas::test

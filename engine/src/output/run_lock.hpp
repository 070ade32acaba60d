// One writer per run directory: the lock (output/file_lock.hpp) of the file
// ".<name>.lock" beside the run directory <name>, taken by the process that
// writes the run (run, resume, replay; the workers of sweep and compare)
// before the directory is created, replaced or reopened, and held until the
// run has ended. A second writer is refused with one line naming the holder.
// The lock file sits beside the directory, not in it, because the directory
// is built in a hidden sibling and renamed into place, and --force replaces
// it whole: the lock covers all of that, and the directory holds only the
// run's own files.
#pragma once

#include <filesystem>
#include <string_view>

#include "output/file_lock.hpp"

namespace arcmas {

class RunLock {
 public:
  /** Take the lock of the run directory @p dir (which need not exist; its
   *  parent must). When another process holds it, a ConfigError
   *  "DIR: run directory in use by pid P on host H: COMMAND; ..." */
  explicit RunLock(const std::filesystem::path& dir);

  /** The lock file of the run directory @p dir: .<name>.lock beside it. */
  static std::filesystem::path file_of(const std::filesystem::path& dir);
  /** Whether @p message (an error line) is RunLock's refusal. */
  static bool is_refusal(std::string_view message);

 private:
  FileLock lock_;
};

}  // namespace arcmas

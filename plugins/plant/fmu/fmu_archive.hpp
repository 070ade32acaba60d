// An FMU archive unpacked into a private temporary folder, which the object
// removes when it goes. The archive is refused before anything is written
// when it is not a zip, when an entry's name is absolute or climbs out with
// "..", when its entries together would unpack to more than a bound (a zip
// bomb: the sizes declared in the archive are checked first, and the bytes
// actually written are counted too, since a declared size can lie), or
// when it has no modelDescription.xml at its top.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace arcmas::plugins::fmu {

/** Why an archive cannot be used; what() names the file and the reason. */
class ArchiveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FmuArchive {
 public:
  /** Unpack @p archive, refusing one that would take more than
   *  @p max_unpacked_bytes. ArchiveError on any refusal. */
  FmuArchive(const std::filesystem::path& archive, std::uint64_t max_unpacked_bytes);
  ~FmuArchive();
  FmuArchive(const FmuArchive&) = delete;
  FmuArchive& operator=(const FmuArchive&) = delete;

  /** The folder the archive was unpacked into. */
  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path model_description() const { return root_ / "modelDescription.xml"; }

 private:
  std::filesystem::path root_;
};

/** Whether a zip entry's name is safe to unpack: relative, no ".." part, no
 *  backslash (read as a separator by some tools), not empty. */
bool safe_entry_name(const std::string& name);

}  // namespace arcmas::plugins::fmu

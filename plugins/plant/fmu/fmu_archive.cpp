#include "fmu_archive.hpp"

#include <cstdlib>
#include <fstream>
#include <memory>
#include <vector>

#include <zip.h>

namespace arcmas::plugins::fmu {

namespace {

struct ZipCloser {
  void operator()(zip_t* z) const { zip_discard(z); }
};
struct ZipFileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};

std::filesystem::path make_private_dir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "arcmas-fmu-XXXXXX").string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw ArchiveError("cannot create a temporary folder to unpack the FMU into");
  return std::filesystem::path(buf.data());
}

}  // namespace

bool safe_entry_name(const std::string& name) {
  if (name.empty() || name.front() == '/' || name.find('\\') != std::string::npos) return false;
  if (name.size() >= 2 && name[1] == ':') return false;  // a drive letter
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t end = name.find('/', start);
    const std::string part = name.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (part == "..") return false;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return true;
}

FmuArchive::FmuArchive(const std::filesystem::path& archive, std::uint64_t max_unpacked_bytes) {
  const std::string where = archive.string();
  if (!std::filesystem::is_regular_file(archive)) throw ArchiveError(where + ": no such file");
  int code = 0;
  std::unique_ptr<zip_t, ZipCloser> zip(zip_open(where.c_str(), ZIP_RDONLY, &code));
  if (!zip) {
    zip_error_t err;
    zip_error_init_with_code(&err, code);
    const std::string why = zip_error_strerror(&err);
    zip_error_fini(&err);
    throw ArchiveError(where + ": not a zip archive (" + why + ")");
  }
  const zip_int64_t n = zip_get_num_entries(zip.get(), 0);
  std::uint64_t declared = 0;
  bool has_description = false;
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    if (zip_stat_index(zip.get(), static_cast<zip_uint64_t>(i), 0, &st) != 0 || !(st.valid & ZIP_STAT_NAME))
      throw ArchiveError(where + ": entry " + std::to_string(i) + " cannot be read");
    const std::string name = st.name;
    if (!safe_entry_name(name))
      throw ArchiveError(where + ": entry '" + name + "' would unpack outside the FMU's folder (an absolute path or '..')");
    if (name == "modelDescription.xml") has_description = true;
    if (st.valid & ZIP_STAT_SIZE) declared += st.size;
    if (declared > max_unpacked_bytes)
      throw ArchiveError(where + ": its entries unpack to more than " + std::to_string(max_unpacked_bytes) +
                         " bytes (the bound max_unpacked_mib)");
  }
  if (!has_description) throw ArchiveError(where + ": no modelDescription.xml at the top of the archive");

  root_ = make_private_dir();
  try {
    std::uint64_t written = 0;
    std::vector<char> buf(1 << 16);
    for (zip_int64_t i = 0; i < n; ++i) {
      const std::string name = zip_get_name(zip.get(), static_cast<zip_uint64_t>(i), 0);
      const auto target = root_ / name;
      if (!name.empty() && name.back() == '/') {
        std::filesystem::create_directories(target);
        continue;
      }
      std::filesystem::create_directories(target.parent_path());
      std::unique_ptr<zip_file_t, ZipFileCloser> in(zip_fopen_index(zip.get(), static_cast<zip_uint64_t>(i), 0));
      if (!in) throw ArchiveError(where + ": entry '" + name + "' cannot be opened: " + zip_strerror(zip.get()));
      std::ofstream out(target, std::ios::binary);
      if (!out) throw ArchiveError(where + ": cannot write " + target.filename().string() + " while unpacking");
      for (;;) {
        const zip_int64_t got = zip_fread(in.get(), buf.data(), buf.size());
        if (got < 0) throw ArchiveError(where + ": entry '" + name + "' is corrupt: " + zip_file_strerror(in.get()));
        if (got == 0) break;
        written += static_cast<std::uint64_t>(got);
        if (written > max_unpacked_bytes)
          throw ArchiveError(where + ": its entries unpack to more than " + std::to_string(max_unpacked_bytes) +
                             " bytes (the bound max_unpacked_mib)");
        out.write(buf.data(), got);
      }
      if (!out) throw ArchiveError(where + ": cannot write " + target.filename().string() + " while unpacking");
    }
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove_all(root_, ec);
    throw;
  }
}

FmuArchive::~FmuArchive() {
  std::error_code ec;  // a folder that cannot be removed is left behind, never an exception here
  std::filesystem::remove_all(root_, ec);
}

}  // namespace arcmas::plugins::fmu

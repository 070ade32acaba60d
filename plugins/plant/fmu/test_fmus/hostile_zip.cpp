// Writes the hostile archives the tests refuse, which `cmake -E tar` will
// not make: hostile_zip OUT ENTRY=FILE... where an entry's name is kept as
// given (e.g. "../x"), and FILE may be "@zeros:N", N zero bytes (which
// deflate to almost nothing: a small zip bomb).
#include <cstdio>
#include <cstdlib>
#include <string>

#include <zip.h>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: hostile_zip OUT ENTRY=FILE...\n");
    return 2;
  }
  std::remove(argv[1]);
  int err = 0;
  zip_t* z = zip_open(argv[1], ZIP_CREATE | ZIP_TRUNCATE, &err);
  if (!z) return 1;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    const auto eq = arg.find('=');
    if (eq == std::string::npos) return 2;
    const std::string name = arg.substr(0, eq), file = arg.substr(eq + 1);
    zip_source_t* src = nullptr;
    if (file.rfind("@zeros:", 0) == 0) {
      const auto n = std::strtoull(file.c_str() + 7, nullptr, 10);
      void* buf = std::calloc(n, 1);
      src = zip_source_buffer(z, buf, n, 1);  // libzip frees it
    } else {
      src = zip_source_file(z, file.c_str(), 0, -1);
    }
    if (!src || zip_file_add(z, name.c_str(), src, ZIP_FL_ENC_UTF_8 | ZIP_FL_OVERWRITE) < 0) {
      std::fprintf(stderr, "hostile_zip: %s: %s\n", name.c_str(), zip_strerror(z));
      return 1;
    }
  }
  return zip_close(z) == 0 ? 0 : 1;
}

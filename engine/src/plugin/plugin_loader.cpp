// Plugin discovery and the load-time handshake.
//
// The checks run in a fixed order and each one only reads fields whose
// meaning the previous checks have established: first that the library has
// our entry point at all, then that it speaks our ABI version and descriptor
// layout, and only then its kind, vtable and name. Every failure is a single
// line "<file>: <what>: expected <x>, found <y>" so that a configuration error
// can be shown to the user as is.
#include "plugin/plugin_loader.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <set>
#include <stdexcept>
#include <string_view>
#include <system_error>

#include "base/build_info.hpp"
#include "base/install_layout.hpp"

namespace arcmas {

namespace fs = std::filesystem;

const char* kind_name(uint32_t kind) {
  switch (kind) {
    case ARCMAS_KIND_PLANT:
      return "plant";
    case ARCMAS_KIND_OPERATOR:
      return "operator";
    case ARCMAS_KIND_ORCHESTRATOR:
      return "orchestrator";
    case ARCMAS_KIND_SUPERVISOR:
      return "supervisor";
    case ARCMAS_KIND_CONTROLLER:
      return "controller";
    case ARCMAS_KIND_LLM:
      return "llm";
    default:
      return "unknown";
  }
}

namespace {

constexpr const char* kPluginSuffix = ".so";

/** The smallest vtable the host accepts for @p kind, its oldest layout (see
 *  abi.h); 0 for an unknown kind. Anything larger is accepted too. */
std::size_t min_vtable_size(uint32_t kind) {
  switch (kind) {
    case ARCMAS_KIND_PLANT:
      return ARCMAS_PLANT_VTABLE_MIN_SIZE;
    case ARCMAS_KIND_OPERATOR:
      return ARCMAS_OPERATOR_VTABLE_MIN_SIZE;
    case ARCMAS_KIND_ORCHESTRATOR:
      return ARCMAS_ORCHESTRATOR_VTABLE_MIN_SIZE;
    case ARCMAS_KIND_SUPERVISOR:
      return ARCMAS_SUPERVISOR_VTABLE_MIN_SIZE;
    case ARCMAS_KIND_CONTROLLER:
      return ARCMAS_CONTROLLER_VTABLE_MIN_SIZE;
    case ARCMAS_KIND_LLM:
      return ARCMAS_LLM_VTABLE_MIN_SIZE;
    default:
      return 0;
  }
}

/** A kind for messages: its name, or the raw number when we do not know it. */
std::string describe_kind(uint32_t kind) {
  std::string name = kind_name(kind);
  if (name == "unknown") return "unknown kind " + std::to_string(kind);
  return name;
}

std::string quoted(const char* s) {
  if (s == nullptr) return "null";
  std::string out(1, '\'');
  out.append(s).push_back('\'');
  return out;
}

[[noreturn]] void fail(const fs::path& file, const std::string& what) {
  throw std::runtime_error(file.string() + ": " + what);
}

template <class A, class B>
[[noreturn]] void mismatch(const fs::path& file, const std::string& what, const A& expected,
                           const B& found) {
  using std::to_string;
  auto str = [](const auto& v) {
    if constexpr (std::is_arithmetic_v<std::decay_t<decltype(v)>>)
      return to_string(v);
    else
      return std::string(v);
  };
  fail(file, what + ": expected " + str(expected) + ", found " + str(found));
}

bool is_plugin_file(const fs::directory_entry& entry) {
  std::error_code ec;
  if (!entry.is_regular_file(ec)) return false;  // follows symlinks
  const std::string name = entry.path().filename().string();
  const std::string_view suffix = kPluginSuffix;
  return name.size() > suffix.size() &&
         name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/** Checks the descriptor of @p file. @p name is empty when loaded by path;
 *  without @p expected, any kind the host knows is accepted. */
void check_descriptor(const fs::path& file, const arcmas_plugin_descriptor* d,
                      std::optional<arcmas_kind> expected, const std::string& name) {
  if (d == nullptr)
    fail(file, std::string(ARCMAS_ENTRY_SYMBOL) +
                   " returned no descriptor: expected a descriptor, found null");
  if (d->abi_version != ARCMAS_ABI_VERSION)
    mismatch(file, "ABI version mismatch", ARCMAS_ABI_VERSION, d->abi_version);
  // Larger sizes come from plugins built against a newer header: the host
  // reads only the layout it knows (see abi.h).
  if (d->struct_size < ARCMAS_DESCRIPTOR_MIN_SIZE)
    mismatch(file, "descriptor size mismatch",
             "at least " + std::to_string(ARCMAS_DESCRIPTOR_MIN_SIZE), d->struct_size);
  if (!expected && min_vtable_size(d->kind) == 0)
    mismatch(file, "unknown kind", "one of plant, operator, orchestrator, supervisor, controller, llm",
             describe_kind(d->kind));
  const arcmas_kind kind = expected.value_or(static_cast<arcmas_kind>(d->kind));
  if (d->kind != static_cast<uint32_t>(kind))
    mismatch(file, "wrong kind", describe_kind(kind), describe_kind(d->kind));
  const std::size_t min_vtable = min_vtable_size(kind);
  if (d->vtable == nullptr)
    mismatch(file, std::string("missing ") + kind_name(kind) + " vtable",
             "a vtable of at least " + std::to_string(min_vtable) + " bytes", "null");
  if (d->vtable_size < min_vtable)
    mismatch(file, std::string(kind_name(kind)) + " vtable size mismatch",
             "at least " + std::to_string(min_vtable), d->vtable_size);
  // Every function inside a kind's minimum layout is required (abi.h).
  const auto* functions = static_cast<void (*const*)()>(d->vtable);
  for (std::size_t i = 0; i < min_vtable / sizeof(void (*)()); ++i)
    if (functions[i] == nullptr)
      mismatch(file, std::string(kind_name(kind)) + " vtable incomplete",
               "required function " + std::to_string(i + 1) + " of " +
                   std::to_string(min_vtable / sizeof(void (*)())),
               "null");
  if (d->create == nullptr || d->destroy == nullptr || d->last_error == nullptr) {
    const char* which = d->create == nullptr    ? "create"
                        : d->destroy == nullptr ? "destroy"
                                                : "last_error";
    mismatch(file, std::string("descriptor incomplete"), std::string("a ") + which + " function",
             "null");
  }
  if (d->name == nullptr)
    mismatch(file, "plugin name missing", name.empty() ? "a name" : quoted(name.c_str()), "null");
  if (!name.empty() && name != d->name)
    mismatch(file, "name mismatch", quoted(name.c_str()), quoted(d->name));
}

}  // namespace

PluginLoader::PluginLoader() {
  // Beside the executable as installed (bin/../lib/arcmas/plugins), so a
  // moved prefix finds its own plugins. An installed arcmas (base/
  // install_layout.hpp) searches nothing else of its own; a build-tree
  // binary, which has no such folder (a missing folder is skipped), goes on
  // to the build tree's plugins and the configured prefix's.
  // A hosting process (the Python module) names its arcmas's plugin folder.
  if (const auto* home = engine_home()) dirs_.push_back(home->plugin_dir);
  if (const auto exe = executable_dir()) dirs_.push_back((*exe / build_info::plugin_dir_from_bin()).lexically_normal());
  if (!running_installed()) {
    dirs_.emplace_back(build_info::build_plugin_dir());
    dirs_.emplace_back(build_info::install_plugin_dir());
  }
  if (const char* env = std::getenv("ARCMAS_PLUGIN_PATH")) {
    std::string_view rest = env;
    while (true) {
      const auto colon = rest.find(':');
      const std::string_view dir = rest.substr(0, colon);
      if (!dir.empty()) dirs_.emplace_back(std::string(dir));
      if (colon == std::string_view::npos) break;
      rest.remove_prefix(colon + 1);
    }
  }
}

PluginLoader::~PluginLoader() {
  // Reverse order of loading, in case one plugin's library depends on another's.
  for (auto it = handles_.rbegin(); it != handles_.rend(); ++it) dlclose(*it);
}

void PluginLoader::add_search_dir(const fs::path& dir) {
  if (!dir.empty()) dirs_.push_back(dir);
}

const LoadedPlugin& PluginLoader::load(const std::string& name, arcmas_kind kind) {
  return load_checked(name, kind);
}

const LoadedPlugin& PluginLoader::load_any(const std::string& name) { return load_checked(name, std::nullopt); }

const LoadedPlugin& PluginLoader::load_checked(const std::string& name, std::optional<arcmas_kind> kind) {
  if (auto it = loaded_.find(name); it != loaded_.end()) {
    // Already loaded and checked; only the kind can differ on a second request.
    const auto* d = it->second.descriptor;
    if (kind && d->kind != static_cast<uint32_t>(*kind))
      mismatch(it->second.path, "wrong kind", describe_kind(*kind), describe_kind(d->kind));
    return it->second;
  }

  const bool by_path = name.find('/') != std::string::npos;
  fs::path file;
  if (by_path) {
    file = name;
    std::error_code ec;
    if (!fs::exists(file, ec)) fail(file, "plugin file not found");
  } else {
    if (name.empty()) throw std::runtime_error("empty plugin name");
    for (const auto& dir : dirs_) {
      fs::path candidate = dir / (name + kPluginSuffix);
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec)) {
        file = candidate;
        break;
      }
    }
    if (file.empty()) {
      std::string searched;
      for (const auto& dir : dirs_) {
        // Marked as `arcmas plugins` marks it: a mistyped folder shows here.
        std::error_code ec;
        searched += (searched.empty() ? "" : ", ") + dir.string() + (fs::is_directory(dir, ec) ? "" : " (absent)");
      }
      std::string avail;
      for (const auto& n : available()) avail += (avail.empty() ? "" : ", ") + n;
      throw std::runtime_error("unknown plugin '" + name + "' (searched: " +
                               (searched.empty() ? "no folders" : searched) +
                               "); available: " + (avail.empty() ? "none" : avail));
    }
  }

  // dlopen treats a name without '/' as a library to look up on the system
  // path; an absolute path makes sure we open exactly the file we found.
  std::error_code ec;
  fs::path absolute = fs::absolute(file, ec);
  if (ec) absolute = file;
  dlerror();
  void* handle = dlopen(absolute.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* why = dlerror();
    fail(file, std::string("dlopen failed: ") + (why ? why : "unknown error"));
  }
  // Kept until the loader goes away, even when the handshake fails below: the
  // library's initialisers have run and something may already refer to it.
  handles_.push_back(handle);

  dlerror();
  void* sym = dlsym(handle, ARCMAS_ENTRY_SYMBOL);
  if (sym == nullptr) fail(file, std::string("missing entry symbol '") + ARCMAS_ENTRY_SYMBOL + "'");
  auto entry = reinterpret_cast<arcmas_entry_fn>(sym);
  const arcmas_plugin_descriptor* descriptor = entry();
  check_descriptor(file, descriptor, kind, by_path ? std::string{} : name);

  auto [it, inserted] = loaded_.emplace(name, LoadedPlugin{file, descriptor});
  (void)inserted;
  return it->second;
}

std::vector<std::string> PluginLoader::available() const {
  std::set<std::string> names;
  for (const auto& f : files()) names.insert(f.name);
  return {names.begin(), names.end()};
}

std::vector<PluginFile> PluginLoader::files() const {
  std::vector<PluginFile> out;
  std::map<std::string, std::size_t> first;  // name -> index in out of the file that wins
  std::set<fs::path> seen_dirs;
  for (const auto& dir : dirs_) {
    // A folder named twice on the path adds nothing the second time.
    if (!seen_dirs.insert(dir.lexically_normal()).second) continue;
    std::vector<fs::path> here;
    std::error_code ec;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
      if (is_plugin_file(*it)) here.push_back(it->path());
    std::sort(here.begin(), here.end());  // directory order is the file system's, not ours
    for (const auto& path : here) {
      const std::string file = path.filename().string();
      PluginFile f{file.substr(0, file.size() - std::strlen(kPluginSuffix)), path, dir, {}};
      if (auto [at, fresh] = first.emplace(f.name, out.size()); !fresh) f.shadowed_by = out[at->second].path;
      out.push_back(std::move(f));
    }
  }
  return out;
}

}  // namespace arcmas

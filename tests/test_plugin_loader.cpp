// The plugin loader: search path, the handshake and its error messages, the
// ABI's growth rule (older, shorter and newer, longer layouts), a plugin
// written in plain C, and that every plugin exports only its entry.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "config/document.hpp"
#include "plugin/plugin_instance.hpp"
#include "plugin/plugin_loader.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using arcmas::OperatorInstance;
using arcmas::PluginLoader;
using arcmas::test::RecordingHost;
using arcmas::test::ScopedPluginPath;
using Catch::Matchers::Contains;
using Catch::Matchers::Equals;

namespace {

const fs::path kFixtures = arcmas::test::test_plugin_dir();

fs::path fixture(const std::string& name) { return kFixtures / (name + ".so"); }

/** The message of the exception load() throws (fails the test if none). */
std::string load_error(PluginLoader& loader, const std::string& name, arcmas_kind kind) {
  try {
    loader.load(name, kind);
  } catch (const std::runtime_error& e) {
    std::string msg = e.what();
    CHECK(msg.find('\n') == std::string::npos);  // one line
    return msg;
  }
  FAIL("loading " << name << " did not throw");
  return {};
}

std::string by_path_error(const std::string& fixture_name, arcmas_kind kind) {
  PluginLoader loader;
  return load_error(loader, fixture(fixture_name).string(), kind);
}

}  // namespace

TEST_CASE("kind_name names every kind", "[loader]") {
  CHECK(std::string(arcmas::kind_name(ARCMAS_KIND_PLANT)) == "plant");
  CHECK(std::string(arcmas::kind_name(ARCMAS_KIND_OPERATOR)) == "operator");
  CHECK(std::string(arcmas::kind_name(ARCMAS_KIND_ORCHESTRATOR)) == "orchestrator");
  CHECK(std::string(arcmas::kind_name(ARCMAS_KIND_SUPERVISOR)) == "supervisor");
  CHECK(std::string(arcmas::kind_name(ARCMAS_KIND_CONTROLLER)) == "controller");
  CHECK(std::string(arcmas::kind_name(ARCMAS_KIND_LLM)) == "llm");
  CHECK(std::string(arcmas::kind_name(42)) == "unknown");
}

TEST_CASE("default search path: beside the executable, build tree, install tree, then ARCMAS_PLUGIN_PATH, then YAML",
          "[loader]") {
  ScopedPluginPath env("/first/env:/second/env::");
  PluginLoader loader;
  loader.add_search_dir("/from/yaml");
  const auto& dirs = loader.search_dirs();
  REQUIRE(dirs.size() == 6);  // empty entries of the variable are skipped
  // The installed layout relative to this process's executable (a moved
  // prefix) comes first, so an installed arcmas never loads the build tree's.
  const auto exe_dir = fs::read_symlink("/proc/self/exe").parent_path();
  CHECK(dirs[0].filename() == "plugins");
  CHECK(dirs[0].parent_path().filename() == "arcmas");
  CHECK(dirs[0].string().rfind(exe_dir.parent_path().string() + "/", 0) == 0);
  CHECK(dirs[1] == arcmas::test::binary_dir() / "plugins");
  CHECK(dirs[3] == fs::path("/first/env"));
  CHECK(dirs[4] == fs::path("/second/env"));
  CHECK(dirs[5] == fs::path("/from/yaml"));
}

TEST_CASE("a broken plugin without the entry symbol", "[loader][handshake]") {
  CHECK_THAT(by_path_error("no_entry", ARCMAS_KIND_OPERATOR),
             Equals(fixture("no_entry").string() +
                    ": missing entry symbol 'arcmas_plugin_entry'"));
}

TEST_CASE("a broken plugin whose entry returns no descriptor", "[loader][handshake]") {
  CHECK_THAT(by_path_error("null_descriptor", ARCMAS_KIND_OPERATOR),
             Equals(fixture("null_descriptor").string() +
                    ": arcmas_plugin_entry returned no descriptor: expected a descriptor, "
                    "found null"));
}

TEST_CASE("a broken plugin of another ABI version", "[loader][handshake]") {
  CHECK_THAT(by_path_error("bad_abi", ARCMAS_KIND_OPERATOR),
             Equals(fixture("bad_abi").string() + ": ABI version mismatch: expected 1, found 99"));
}

TEST_CASE("a broken plugin with a descriptor shorter than the oldest layout",
          "[loader][handshake]") {
  const auto minimum = ARCMAS_DESCRIPTOR_MIN_SIZE;
  CHECK_THAT(by_path_error("bad_struct_size", ARCMAS_KIND_OPERATOR),
             Equals(fixture("bad_struct_size").string() +
                    ": descriptor size mismatch: expected at least " + std::to_string(minimum) +
                    ", found " + std::to_string(minimum - sizeof(void*))));
}

TEST_CASE("a broken plugin declaring a kind number nobody knows", "[loader][handshake]") {
  CHECK_THAT(by_path_error("unknown_kind", ARCMAS_KIND_OPERATOR),
             Equals(fixture("unknown_kind").string() +
                    ": wrong kind: expected operator, found unknown kind 42"));
}

TEST_CASE("a working plugin asked for as another kind", "[loader][handshake]") {
  CHECK_THAT(by_path_error("c_operator", ARCMAS_KIND_PLANT),
             Equals(fixture("c_operator").string() +
                    ": wrong kind: expected plant, found operator"));
  CHECK_THAT(by_path_error("c_operator", ARCMAS_KIND_LLM),
             Equals(fixture("c_operator").string() + ": wrong kind: expected llm, found operator"));

  // The real thing, once the built-in plant exists: a plant is not an operator.
  const fs::path cowbarn = arcmas::test::binary_dir() / "plugins" / "cowbarn.so";
  if (fs::exists(cowbarn)) {
    PluginLoader loader;
    CHECK_THAT(load_error(loader, "cowbarn", ARCMAS_KIND_OPERATOR),
               Equals(cowbarn.string() + ": wrong kind: expected operator, found plant"));
  } else {
    WARN("no built-in cowbarn plugin in this build; checked the C operator only");
  }
}

TEST_CASE("a broken plugin without a vtable", "[loader][handshake]") {
  CHECK_THAT(by_path_error("null_vtable", ARCMAS_KIND_OPERATOR),
             Equals(fixture("null_vtable").string() +
                    ": missing operator vtable: expected a vtable of at least " +
                    std::to_string(ARCMAS_OPERATOR_VTABLE_MIN_SIZE) + " bytes, found null"));
}

TEST_CASE("a broken plugin with a vtable shorter than the oldest layout", "[loader][handshake]") {
  const auto minimum = ARCMAS_OPERATOR_VTABLE_MIN_SIZE;
  CHECK_THAT(by_path_error("bad_vtable_size", ARCMAS_KIND_OPERATOR),
             Equals(fixture("bad_vtable_size").string() +
                    ": operator vtable size mismatch: expected at least " +
                    std::to_string(minimum) + ", found " +
                    std::to_string(minimum - sizeof(void*))));
}

TEST_CASE("a NULL function inside a kind's minimum layout is refused", "[loader][abi]") {
  CHECK_THAT(by_path_error("null_propose", ARCMAS_KIND_OPERATOR),
             Equals(fixture("null_propose").string() +
                    ": operator vtable incomplete: expected required function 2 of 3, found null"));
}

namespace {

/** An instance of the operator fixture @p so through the host's own wrapper. */
struct HostedOperator {
  PluginLoader loader;
  const arcmas::LoadedPlugin& plugin;
  arcmas::Document doc;
  OperatorInstance op;
  explicit HostedOperator(const std::string& so)
      : plugin(loader.load(fixture(so).string(), ARCMAS_KIND_OPERATOR)),
        doc(arcmas::load_yaml_text("agent:\n  params: {u: 7.5}\n", "agent.yaml")),
        op(plugin, doc, "/agent/params",
           nlohmann::json{{"name", "agent"}, {"signals", nlohmann::json::array()}, {"period_s", 60}, {"sample_period_s", 2}, {"mv", "u1"}, {"initial_u", 0}, {"seed", 1}, {"signal_info", nlohmann::json::object()}, {"mv_info", {{"u1", {{"unit", "%"}, {"format", ".1f"}, {"min", 0}, {"max", 100}}}}}}) {}
  /** One poll and the applied value, as a run does them. */
  double poll() {
    const arcmas_observation obs{0, nullptr, 0};
    const double u = op.propose(obs).u;
    op.applied(0, u);
    return u;
  }
};

}  // namespace

TEST_CASE("an operator built before an optional function was appended still loads and runs",
          "[loader][growth]") {
  HostedOperator h("c_operator_older");
  const arcmas_plugin_descriptor* d = h.plugin.descriptor;
  REQUIRE(d->vtable_size == offsetof(arcmas_operator_vtable, counters));
  // What lies past the reported size is not the plugin's to offer: the
  // fixture keeps a counters function there that the host must not call.
  REQUIRE(static_cast<const arcmas_operator_vtable*>(d->vtable)->counters != nullptr);

  CHECK(h.poll() == 7.5);
  CHECK(h.op.record() == R"({"polls":1,"applied":1})");
  CHECK(h.op.counters() == nlohmann::json::object());
}

TEST_CASE(
    "a plugin built against a newer header loads, and what the host does not know "
    "is ignored",
    "[loader][growth]") {
  HostedOperator h("c_operator_newer");
  const arcmas_plugin_descriptor* d = h.plugin.descriptor;
  CHECK(d->struct_size == sizeof(arcmas_plugin_descriptor) + sizeof(void*));
  CHECK(d->vtable_size == sizeof(arcmas_operator_vtable) + sizeof(void*));
  CHECK(std::string(d->name) == "c_operator_newer");

  CHECK(h.poll() == 7.5);
  CHECK(h.op.describe() == nlohmann::json{{"log", "on_change"}});
  CHECK(h.op.record() == R"({"polls":1,"applied":1})");
  CHECK(h.op.counters() == nlohmann::json::object());  // NULL in the part the host knows
}

TEST_CASE("a plugin whose descriptor name is not its file name", "[loader][handshake]") {
  PluginLoader loader;
  loader.add_search_dir(kFixtures);
  CHECK_THAT(load_error(loader, "name_mismatch", ARCMAS_KIND_OPERATOR),
             Equals(fixture("name_mismatch").string() +
                    ": name mismatch: expected 'name_mismatch', found 'not_the_file_name'"));

  // By path the file name is not a promise, so the same file loads.
  PluginLoader by_path;
  const auto& p = by_path.load(fixture("name_mismatch").string(), ARCMAS_KIND_OPERATOR);
  CHECK(std::string(p.descriptor->name) == "not_the_file_name");
}

TEST_CASE("a path that does not exist, or is not a shared object", "[loader]") {
  const fs::path missing = kFixtures / "no_such_plugin.so";
  CHECK_THAT(by_path_error("no_such_plugin", ARCMAS_KIND_OPERATOR),
             Equals(missing.string() + ": plugin file not found"));

  arcmas::test::TempDir tmp("loader-not-elf");
  const fs::path junk = tmp.path() / "junk.so";
  arcmas::test::write_file(junk, "this is not an ELF file\n");
  PluginLoader loader;
  const std::string msg = load_error(loader, junk.string(), ARCMAS_KIND_OPERATOR);
  CHECK_THAT(msg, Contains(junk.string() + ": dlopen failed: "));
}

TEST_CASE("an unknown name lists the folders searched and the plugins available", "[loader]") {
  ScopedPluginPath env("/no/such/folder");
  PluginLoader loader;
  loader.add_search_dir(kFixtures);
  const std::string msg = load_error(loader, "pii", ARCMAS_KIND_OPERATOR);

  std::string searched;
  for (const auto& d : loader.search_dirs()) {
    std::error_code ec;
    searched += (searched.empty() ? "" : ", ") + d.string() + (std::filesystem::is_directory(d, ec) ? "" : " (absent)");
  }
  std::string available;
  for (const auto& n : loader.available()) available += (available.empty() ? "" : ", ") + n;

  CHECK_THAT(msg, Equals("unknown plugin 'pii' (searched: " + searched + "); available: " +
                         available));
  // A folder that does not exist is named as such; one that does is not.
  CHECK_THAT(msg, Contains("/no/such/folder (absent)"));
  CHECK_THAT(msg, Contains(kFixtures.string() + ",") || Contains(kFixtures.string() + ")"));
  // The fixtures are listed, sorted, without their suffix.
  CHECK_THAT(msg, Contains("bad_abi, bad_struct_size, bad_vtable_size, bouncing_ball, c_operator"));
  const auto names = loader.available();
  CHECK(std::is_sorted(names.begin(), names.end()));
}

TEST_CASE("ARCMAS_PLUGIN_PATH is searched, before the folders from YAML", "[loader]") {
  // A decoy "c_operator.so" that is really the bad_abi fixture shows which
  // folder was picked.
  arcmas::test::TempDir decoy("loader-decoy");
  fs::copy_file(fixture("bad_abi"), decoy.path() / "c_operator.so");

  {
    ScopedPluginPath env(kFixtures.string());
    PluginLoader loader;
    loader.add_search_dir(decoy.path());
    const auto& p = loader.load("c_operator", ARCMAS_KIND_OPERATOR);
    CHECK(p.path == fixture("c_operator"));
    CHECK(std::string(p.descriptor->name) == "c_operator");
  }
  {
    ScopedPluginPath env(decoy.path().string());
    PluginLoader loader;
    loader.add_search_dir(kFixtures);
    CHECK_THAT(load_error(loader, "c_operator", ARCMAS_KIND_OPERATOR),
               Equals((decoy.path() / "c_operator.so").string() +
                      ": ABI version mismatch: expected 1, found 99"));
  }
  {
    // Without the variable the fixtures are not found at all.
    ScopedPluginPath env("");
    PluginLoader loader;
    CHECK_THAT(load_error(loader, "c_operator", ARCMAS_KIND_OPERATOR),
               Contains("unknown plugin 'c_operator'"));
  }
}

TEST_CASE("loading the same name twice returns the same plugin", "[loader]") {
  PluginLoader loader;
  loader.add_search_dir(kFixtures);
  const auto& a = loader.load("c_operator", ARCMAS_KIND_OPERATOR);
  const auto& b = loader.load("c_operator", ARCMAS_KIND_OPERATOR);
  CHECK(&a == &b);
  CHECK(a.descriptor == b.descriptor);
  // ... and still refuses it as another kind.
  CHECK_THAT(load_error(loader, "c_operator", ARCMAS_KIND_PLANT),
             Equals(fixture("c_operator").string() +
                    ": wrong kind: expected plant, found operator"));
}

TEST_CASE("an operator written in plain C works through the vtable", "[loader][c]") {
  PluginLoader loader;
  loader.add_search_dir(kFixtures);
  const auto& plugin = loader.load("c_operator", ARCMAS_KIND_OPERATOR);
  const arcmas_plugin_descriptor* d = plugin.descriptor;
  REQUIRE(d != nullptr);
  CHECK(std::string(d->version) == "1.0.0");
  REQUIRE(d->param_schema != nullptr);
  const auto schema = nlohmann::json::parse(d->param_schema);
  CHECK(schema["required"] == nlohmann::json::array({"u"}));

  const auto* vt = static_cast<const arcmas_operator_vtable*>(d->vtable);
  RecordingHost host;
  const char* context = R"({"name":"c_agent","signals":["T","L"],"period_s":60,"seed":1})";

  SECTION("create, propose, applied, record, destroy") {
    arcmas_instance inst = d->create(&host.host, R"({ "u" : -12.5e1 })", context);
    REQUIRE(inst != nullptr);
    CHECK(nlohmann::json::parse(vt->describe(inst)) == nlohmann::json{{"log", "on_change"}});

    const double signals[2] = {20.0, 0.5};
    arcmas_observation obs{60'000'000, signals, 2};
    arcmas_proposal out{0.0, -1, nullptr};
    REQUIRE(vt->propose(inst, &obs, &out) == ARCMAS_OK);
    CHECK(out.u == -125.0);
    CHECK(out.mode == 0);
    CHECK(std::string(out.mode_name) == "CONST");
    REQUIRE(vt->propose(inst, &obs, &out) == ARCMAS_OK);
    CHECK(vt->applied(inst, 60'000'000, -100.0) == ARCMAS_OK);
    REQUIRE(vt->record != nullptr);
    CHECK(nlohmann::json::parse(vt->record(inst)) == nlohmann::json{{"polls", 2}, {"applied", 1}});

    // A failed call reports through last_error.
    CHECK(vt->propose(inst, nullptr, &out) == ARCMAS_ERROR);
    CHECK_THAT(std::string(d->last_error(inst)), Contains("without an observation"));
    d->destroy(inst);
    CHECK(host.param_errors.empty());
  }

  SECTION("decimal parameters come out exactly") {
    arcmas_instance inst = d->create(&host.host, R"({"name":"u","u":42.5})", context);
    REQUIRE(inst != nullptr);
    arcmas_observation obs{0, nullptr, 0};
    arcmas_proposal out{};
    REQUIRE(vt->propose(inst, &obs, &out) == ARCMAS_OK);
    CHECK(out.u == 42.5);
    d->destroy(inst);
  }

  SECTION("a missing parameter is reported through param_error") {
    CHECK(d->create(&host.host, R"({"v": 3})", context) == nullptr);
    REQUIRE(host.param_errors.size() == 1);
    CHECK(host.param_errors[0].first == "u");
    CHECK(host.param_errors[0].second == "missing required parameter");
  }

  SECTION("a parameter that is not a number is reported through param_error") {
    CHECK(d->create(&host.host, R"({"u": "fast"})", context) == nullptr);
    REQUIRE(host.param_errors.size() == 1);
    CHECK(host.param_errors[0].first == "u");
    CHECK(host.param_errors[0].second == "expected a number");
  }
}

namespace {

/** Defined dynamic symbols of @p so that are functions, minus the linker's own. */
std::set<std::string> exported_functions(const fs::path& so, std::string& listing) {
  const auto r = arcmas::test::run_command("nm -D --defined-only '" + so.string() + "'");
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  listing = r.output;
  static const std::set<std::string> kIgnore = {"_init", "_fini", "__bss_start", "_edata",
                                                "_end"};
  std::set<std::string> functions;
  std::istringstream lines(r.output);
  std::string line;
  while (std::getline(lines, line)) {
    // "<address> <type> <name>[@version]"
    std::istringstream fields(line);
    std::string address, type, name;
    if (!(fields >> address >> type >> name)) continue;
    if (const auto at = name.find('@'); at != std::string::npos) name.resize(at);
    if (kIgnore.count(name)) continue;
    // Global text (T), weak (W, V) and indirect (i) symbols are callable.
    if (type == "T" || type == "W" || type == "V" || type == "i") functions.insert(name);
  }
  return functions;
}

}  // namespace

TEST_CASE("plugins export nothing but their entry point", "[loader][exports]") {
  std::vector<fs::path> plugins;
  const fs::path builtin_dir = arcmas::test::binary_dir() / "plugins";
  std::error_code ec;
  for (fs::directory_iterator it(builtin_dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".so") plugins.push_back(it->path());
  if (plugins.empty()) WARN("no built-in plugins in " << builtin_dir << " yet; fixtures only");
  const std::size_t n_builtin = plugins.size();
  for (const char* f : {"c_operator", "c_operator_older", "c_operator_newer", "lag_plant",
                        "lag_plant_fd", "bad_abi", "bad_struct_size", "bad_vtable_size",
                        "name_mismatch", "null_descriptor", "null_vtable", "unknown_kind"})
    plugins.push_back(fixture(f));
  std::sort(plugins.begin(), plugins.begin() + static_cast<std::ptrdiff_t>(n_builtin));

  for (const auto& so : plugins) {
    std::string listing;
    const auto functions = exported_functions(so, listing);
    INFO(so.string() << " exports:\n"
                     << listing);
    CHECK(functions == std::set<std::string>{"arcmas_plugin_entry"});
  }

  // The fixture whose entry point is misspelt exports nothing at all.
  std::string listing;
  const auto functions = exported_functions(fixture("no_entry"), listing);
  INFO("no_entry.so exports:\n"
       << listing);
  CHECK(functions.empty());
}

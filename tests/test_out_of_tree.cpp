// The installed SDK works for someone outside this tree: install it into a
// fresh prefix, build examples/out_of_tree_operator against that prefix only,
// and load the result through the engine's loader like any other plugin.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "plugin/plugin_loader.hpp"
#include "cmake_driver.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using arcmas::PluginLoader;
using arcmas::test::cmake;
using arcmas::test::configure_against;
using arcmas::test::RecordingHost;
using arcmas::test::run_command;
using arcmas::test::run_ok;
using arcmas::test::ScopedPluginPath;
using arcmas::test::sh;
using Catch::Matchers::Contains;

namespace {

/** Drives the deadband operator through its C vtable. */
struct Deadband {
  const arcmas_plugin_descriptor* d;
  const arcmas_operator_vtable* vt;
  arcmas_instance inst;
  Deadband(const arcmas_plugin_descriptor* desc, RecordingHost& host, const nlohmann::json& params)
      : d(desc), vt(static_cast<const arcmas_operator_vtable*>(desc->vtable)) {
    const nlohmann::json context = {
        {"name", "heater"}, {"signals", {"L", "T"}}, {"period_s", 60.0}, {"seed", 1}};
    inst = d->create(&host.host, params.dump().c_str(), context.dump().c_str());
  }
  ~Deadband() {
    if (inst) d->destroy(inst);
  }
  arcmas_proposal poll(double temperature) {
    const double signals[2] = {0.5, temperature};
    arcmas_observation obs{t_us, signals, 2};
    t_us += 60'000'000;
    arcmas_proposal p{-1.0, -1, nullptr};
    REQUIRE(vt->propose(inst, &obs, &p) == ARCMAS_OK);
    return p;
  }
  int64_t t_us{0};
};

/** The example, installed SDK and build: made once per process, since Catch
 *  runs the test case again from the top for each of its sections. */
struct BuiltExample {
  std::unique_ptr<arcmas::test::TempDir> tmp;
  fs::path prefix, build, so;
};

const BuiltExample& built_example() {
  static std::optional<BuiltExample> built;
  if (built) return *built;

  BuiltExample b;
  const fs::path example = arcmas::test::source_dir() / "examples" / "out_of_tree_operator";
  b.tmp = std::make_unique<arcmas::test::TempDir>("out-of-tree");
  b.prefix = b.tmp->path() / "prefix";
  b.build = b.tmp->path() / "build";

  // Only the "sdk" component (headers, the arcmas::sdk target, the CMake
  // package and ArcmasPlugin.cmake): it is all a plugin author needs, and it
  // does not require every other target of this tree to be built first.
  run_ok(cmake() + " --install " + sh(arcmas::test::binary_dir().string()) + " --prefix " +
         sh(b.prefix.string()) + " --component sdk");
  REQUIRE(fs::exists(b.prefix / "include" / "arcmas" / "sdk" / "plugin.hpp"));

  run_ok(configure_against(example, b.build, b.prefix));
  // The package came from the temporary prefix, not from this source tree.
  CHECK_THAT(arcmas::test::read_file(b.build / "CMakeCache.txt"),
             Contains("arcmas_DIR:PATH=" + (b.prefix / "lib" / "cmake" / "arcmas").string()));
  run_ok(cmake() + " --build " + sh(b.build.string()));

  b.so = b.build / "deadband.so";
  REQUIRE(fs::exists(b.so));
  built = std::move(b);
  return *built;
}

}  // namespace

TEST_CASE("an operator built out of tree against the installed SDK loads and runs",
          "[sdk][install][slow]") {
  const BuiltExample& ex = built_example();
  const fs::path& so = ex.so;
  {
    // Its only export is the entry point, as for the built-in plugins.
    const auto nm = run_command("nm -D --defined-only " + sh(so.string()));
    INFO(nm.output);
    CHECK_THAT(nm.output, Contains(" T arcmas_plugin_entry"));
  }

  PluginLoader loader;
  const auto& plugin = loader.load(so.string(), ARCMAS_KIND_OPERATOR);
  const arcmas_plugin_descriptor* d = plugin.descriptor;
  CHECK(std::string(d->name) == "deadband");
  CHECK(std::string(d->version) == "1.0.0");
  REQUIRE(d->param_schema != nullptr);
  const auto schema = nlohmann::json::parse(d->param_schema);
  CHECK(schema["required"] == nlohmann::json::array({"cv", "sp", "u_low", "u_high"}));
  CHECK(schema["properties"].contains("band"));

  RecordingHost host;
  const nlohmann::json params = {
      {"cv", "T"}, {"sp", 20.0}, {"u_low", 5.0}, {"u_high", 80.0}, {"band", 2.0}};

  SECTION("on below the band, off above it, hold inside it") {
    Deadband op(d, host, params);
    REQUIRE(op.inst != nullptr);
    CHECK(nlohmann::json::parse(op.vt->describe(op.inst)) ==
          nlohmann::json{{"log", "on_change"}});
    auto p = op.poll(20.0);  // inside the band, never switched: off
    CHECK(p.u == 5.0);
    CHECK(std::string(p.mode_name) == "LOW");
    p = op.poll(18.9);  // below 19: on
    CHECK(p.u == 80.0);
    CHECK(p.mode == 1);
    CHECK(std::string(p.mode_name) == "HIGH");
    CHECK(op.poll(20.9).u == 80.0);  // back inside: still on
    CHECK(op.poll(21.1).u == 5.0);   // above 21: off
    CHECK(op.poll(19.5).u == 5.0);   // inside: still off
    CHECK(op.vt->applied(op.inst, op.t_us, 5.0) == ARCMAS_OK);
    const auto rec = nlohmann::json::parse(op.vt->record(op.inst));
    CHECK(rec["cv"] == 19.5);
    CHECK(rec["on"] == false);
  }

  SECTION("reverse swaps the sides") {
    auto reversed = params;
    reversed["reverse"] = true;
    Deadband op(d, host, reversed);
    REQUIRE(op.inst != nullptr);
    CHECK(op.poll(22.0).u == 80.0);
    CHECK(op.poll(18.0).u == 5.0);
  }

  SECTION("a bad parameter comes back through param_error with its key") {
    auto bad = params;
    bad["cv"] = "P";
    Deadband op(d, host, bad);
    CHECK(op.inst == nullptr);
    REQUIRE(host.param_errors.size() == 1);
    CHECK(host.param_errors[0].first == "cv");
    CHECK_THAT(host.param_errors[0].second, Contains("unknown signal 'P'"));

    host.param_errors.clear();
    bad = params;
    bad["band"] = 0.0;
    Deadband op2(d, host, bad);
    CHECK(op2.inst == nullptr);
    REQUIRE(host.param_errors.size() == 1);
    CHECK(host.param_errors[0].first == "band");
  }

  SECTION("installed next to the engine's plugins, it is found by name") {
    const fs::path plugin_prefix = ex.tmp->path() / "plugin-prefix";
    run_ok(cmake() + " --install " + sh(ex.build.string()) + " --prefix " +
           sh(plugin_prefix.string()));
    const fs::path dir = plugin_prefix / "lib" / "arcmas" / "plugins";
    REQUIRE(fs::exists(dir / "deadband.so"));
    ScopedPluginPath env(dir.string());
    PluginLoader by_name;
    const auto& found = by_name.load("deadband", ARCMAS_KIND_OPERATOR);
    CHECK(found.path == dir / "deadband.so");
    Deadband op(found.descriptor, host, params);
    REQUIRE(op.inst != nullptr);
    CHECK(op.poll(10.0).u == 80.0);
  }

  SECTION("it runs in a scenario through the CLI, found via ARCMAS_PLUGIN_PATH") {
    const fs::path plugin_prefix = ex.tmp->path() / "cli-prefix";
    run_ok(cmake() + " --install " + sh(ex.build.string()) + " --prefix " + sh(plugin_prefix.string()));
    const fs::path dir = plugin_prefix / "lib" / "arcmas" / "plugins";
    // The validation-swap architecture with the heater PI replaced by the
    // out-of-tree on/off operator.
    std::string arch = arcmas::test::read_file(arcmas::test::scenario("arc_mas"));
    const std::string from =
        "{name: tc_heater, plugin: pi, mv: u2, period: sample, params: {cv: T, sp: sp_tc_heater, Kc: 18.08,  Ti: 334 s}, "
        "priority: comfort}";
    const auto at = arch.find(from);
    REQUIRE(at != std::string::npos);
    arch.replace(at, from.size(),
                 "{name: tc_heater, plugin: deadband, mv: u2, period: sample, "
                 "params: {cv: T, sp: 4, u_low: 0, u_high: 100, band: 1}}");
    const fs::path arch_file = ex.tmp->path() / "arc_deadband.yaml";
    arcmas::test::write_file(arch_file, arch);
    const fs::path out = ex.tmp->path() / "cli-run";
    const auto r = run_command("ARCMAS_PLUGIN_PATH=" + sh(dir.string()) + " " +
                               sh(arcmas::test::cli_path().string()) + " run " +
                               sh(arcmas::test::scenario("case_iib").string()) + " " + sh(arch_file.string()) +
                               " --out " + sh(out.string()) + " -q --set duration=10h");
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    // The heater agent's log shows it switching both ways as T_out falls.
    const std::string log = arcmas::test::read_file(out / "agents" / "tc_heater.jsonl");
    CHECK_THAT(log, Contains("\"mode\":\"HIGH\""));
    CHECK_THAT(log, Contains("\"mode\":\"LOW\""));
    const auto manifest = nlohmann::json::parse(arcmas::test::read_file(out / "manifest.json"));
    bool listed = false;
    for (const auto& p : manifest.at("plugins")) listed = listed || p.at("plugin") == "deadband";
    CHECK(listed);
  }
}

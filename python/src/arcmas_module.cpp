// arcmas._arcmas: the engine as a Python extension. This layer is thin on
// purpose: each function calls what the CLI's command calls, releases the
// GIL while the engine works, and returns plain values (status, message,
// JSON text, columns); the package's Python side (arcmas/__init__.py) turns
// them into Run objects, tables and exceptions.
#include <dlfcn.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "base/build_info.hpp"
#include "base/errors.hpp"
#include "base/install_layout.hpp"
#include "base/run_status.hpp"
#include "campaign/campaign.hpp"
#include "campaign/compare.hpp"
#include "campaign/runner.hpp"
#include "campaign/sweep.hpp"
#include "codec/output_file.hpp"
#include "config/document.hpp"
#include "config/schema_dir.hpp"
#include "output/csv_field.hpp"
#include "report/collect.hpp"
#include "run/experiment.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace {

const char* status_name(arcmas::RunStatus s) {
  switch (s) {
    case arcmas::RunStatus::complete:
      return "complete";
    case arcmas::RunStatus::failed:
      return "failed";
    case arcmas::RunStatus::bad_input:
      return "bad_input";
  }
  return "failed";
}

// The folder of this extension's own shared object.
fs::path module_dir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<const void*>(&module_dir), &info) == 0 || info.dli_fname == nullptr)
    throw std::runtime_error("arcmas: cannot find the module's own file (dladdr failed)");
  std::error_code ec;
  const fs::path file = fs::canonical(info.dli_fname, ec);
  return (ec ? fs::absolute(info.dli_fname) : file).parent_path();
}

// Where the arcmas of this module is. Installed, the package sits at
// <prefix>/<python dir>/arcmas and bin/arcmas, with the marker beside it,
// is found relative to it, so a moved prefix still works; in the build tree
// there is no such bin/ and the build tree's executable, plugins and the
// source tree's schemas are used.
arcmas::EngineHome locate_home() {
  const fs::path package = module_dir();
  const fs::path exe = (package / ARCMAS_PY_BIN_FROM_PACKAGE / "arcmas").lexically_normal();
  const fs::path bin = exe.parent_path();
  std::error_code ec;
  const fs::path data = (bin / arcmas::build_info::data_dir_from_bin() / "arcmas").lexically_normal();
  if (fs::is_regular_file(exe, ec) && fs::is_regular_file(data / "installed", ec))
    return {exe, (bin / arcmas::build_info::plugin_dir_from_bin()).lexically_normal(), data / "schemas"};
  return {ARCMAS_PY_BUILD_EXECUTABLE, arcmas::build_info::build_plugin_dir(), arcmas::build_info::source_schema_dir()};
}

py::dict home_dict() {
  const auto* home = arcmas::engine_home();
  py::dict d;
  d["executable"] = home->executable.string();
  d["plugin_dir"] = home->plugin_dir.string();
  d["schema_dir"] = arcmas::schema_dir().string();
  d["installed"] = arcmas::running_installed();
  d["version"] = arcmas::build_info::version();
  return d;
}

// Runs @p body with the GIL released and returns "" or the message of the
// ConfigError it threw; anything else it throws is raised as RuntimeError
// once the GIL is back.
template <class Body>
std::string config_problem(Body&& body) {
  std::string problem, other;
  {
    py::gil_scoped_release released;
    try {
      body();
    } catch (const arcmas::ConfigError& e) {
      problem = e.what();
    } catch (const std::exception& e) {
      other = e.what();
    }
  }
  if (!other.empty()) throw std::runtime_error(other);
  return problem;
}

// One engine call at a time per process: a run's stop handlers and the
// runner's signal forwarding are process-wide. A second Python thread's
// call waits here, without the GIL.
std::mutex& engine_mutex() {
  static std::mutex m;
  return m;
}

py::dict run(const fs::path& scenario, const fs::path& architecture, const std::vector<std::string>& overrides,
             std::optional<std::uint64_t> seed, const fs::path& out, bool force) {
  arcmas::RunRequest req;
  req.scenario = scenario;
  req.architecture = architecture;
  req.overrides = overrides;
  req.seed = seed;
  req.out = out;
  req.force = force;
  arcmas::RunOutcome r;
  {
    py::gil_scoped_release released;
    const std::lock_guard<std::mutex> one_at_a_time(engine_mutex());
    r = arcmas::run_experiment(req);
  }
  py::dict d;
  d["status"] = status_name(r.status);
  d["dir"] = r.dir.string();
  d["metrics"] = r.status == arcmas::RunStatus::complete ? r.metrics.dump() : std::string("null");
  d["error"] = r.error;
  return d;
}

std::string validate_run(const fs::path& scenario, const fs::path& architecture,
                         const std::vector<std::string>& overrides, std::optional<std::uint64_t> seed) {
  return config_problem([&] { (void)arcmas::validate_run(scenario, architecture, overrides, seed); });
}

std::string validate_file(const fs::path& file, const std::vector<std::string>& overrides,
                          std::optional<std::uint64_t> seed) {
  return config_problem([&] { arcmas::validate_file(file, overrides, seed); });
}

std::string validate_campaign(const fs::path& file) {
  return config_problem([&] { (void)arcmas::checked_campaign(file); });
}

// The top-level keys of a YAML file, as `validate` decides what it is;
// none for a file that does not parse (its validation says why).
std::vector<std::string> top_keys(const fs::path& file) {
  std::vector<std::string> keys;
  try {
    const arcmas::Document doc = arcmas::load_yaml_file(file);
    if (doc.json.is_object())
      for (const auto& [k, _] : doc.json.items()) keys.push_back(k);
  } catch (const std::exception&) {
  }
  return keys;
}

py::dict compare(const fs::path& scenario, const std::vector<fs::path>& architectures,
                 const std::vector<std::string>& overrides, const std::string& seeds, unsigned jobs,
                 std::optional<fs::path> out, bool force, bool progress) {
  arcmas::CompareRequest req;
  req.scenario = scenario;
  req.architectures = architectures;
  req.overrides = overrides;
  req.seeds = seeds;
  req.jobs = jobs;
  req.out = out;
  req.force = force;
  req.command_line = "arcmas.compare(...) from Python";
  req.progress = progress ? stderr : nullptr;
  arcmas::CompareOutcome r;
  bool interrupted = false;
  {
    py::gil_scoped_release released;
    const std::lock_guard<std::mutex> one_at_a_time(engine_mutex());
    r = arcmas::run_compare(req);
    interrupted = arcmas::runner_interrupted();
  }
  py::dict d;
  d["status"] = status_name(r.status);
  d["dir"] = r.dir.string();
  d["runs"] = r.runs;
  d["failed"] = r.failed;
  d["error"] = r.error;
  d["figures_note"] = r.figures_note;
  d["interrupted"] = interrupted;
  return d;
}

py::dict sweep(const fs::path& campaign, const fs::path& out, unsigned jobs, const std::string& shard, bool verify,
               bool progress) {
  arcmas::SweepRequest req;
  req.campaign = campaign;
  req.out = out;
  req.jobs = jobs;
  req.verify = verify;
  req.progress = progress ? stderr : nullptr;
  py::dict d;
  if (!shard.empty()) {
    try {
      req.shard = arcmas::parse_shard(shard);
    } catch (const arcmas::ConfigError& e) {
      d["status"] = "bad_input";
      d["error"] = std::string(e.what());
      return d;
    }
  }
  arcmas::SweepOutcome r;
  bool interrupted = false;
  {
    py::gil_scoped_release released;
    const std::lock_guard<std::mutex> one_at_a_time(engine_mutex());
    r = arcmas::run_sweep(req);
    interrupted = arcmas::runner_interrupted();
  }
  d["status"] = status_name(r.status);
  d["error"] = r.error;
  d["planned"] = r.planned;
  d["selected"] = r.selected;
  d["skipped"] = r.skipped;
  d["damaged"] = r.damaged;
  d["ran"] = r.ran;
  d["failed"] = r.failed;
  d["in_use"] = r.in_use;
  d["interrupted"] = interrupted;
  return d;
}

py::dict collect(const fs::path& dir, const std::vector<std::string>& by) {
  arcmas::CollectRequest req;
  req.dir = dir;
  req.by = by;
  arcmas::CollectOutcome r;
  std::string problem = config_problem([&] { r = arcmas::collect(req); });
  py::dict d;
  d["error"] = problem;
  d["runs"] = r.runs;
  d["complete"] = r.complete;
  d["groups"] = r.groups;
  std::vector<std::string> written;
  for (const auto& f : r.written) written.push_back(f.string());
  d["written"] = written;
  return d;
}

// One output file of a run directory, plain or compressed, as far as its
// whole lines go: {"text": bytes, "ended": bool, "short": why it stops short
// or "", "damage": ""}; None when the directory has no such output.
py::object read_output(const fs::path& dir, const std::string& name) {
  const fs::path file = arcmas::find_output(dir, name);
  if (file.empty()) return py::none();
  arcmas::DecodedText d;
  std::string problem = config_problem([&] { d = arcmas::read_output(file); });
  if (!problem.empty()) throw std::runtime_error(problem);
  py::dict out;
  out["file"] = file.string();
  out["text"] = py::bytes(d.text);
  out["ended"] = d.ended;
  out["short"] = arcmas::stops_short(file, d);
  out["damage"] = d.damage;
  return out;
}

bool parse_double(std::string_view s, double& v) {
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && end == s.data() + s.size();
}

// The columns of a CSV text as arcmas writes it (output/csv_field.hpp): a
// list of (name, values), the values a float64 array where every non-empty
// field of the column is a number (an empty one is NaN), else a list of str.
py::list parse_csv(const py::buffer& data) {
  const py::buffer_info buf = data.request();
  const std::string_view text(static_cast<const char*>(buf.ptr), static_cast<std::size_t>(buf.size * buf.itemsize));
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> fields;
  {
    py::gil_scoped_release released;
    std::size_t pos = 0;
    bool header = true;
    while (pos < text.size()) {
      std::size_t nl = text.find('\n', pos);
      if (nl == std::string_view::npos) nl = text.size();
      std::string_view line = text.substr(pos, nl - pos);
      pos = nl + 1;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      if (line.empty()) continue;
      std::vector<std::string> row = arcmas::csv_split(std::string(line));
      if (header) {
        names = std::move(row);
        fields.resize(names.size());
        header = false;
        continue;
      }
      row.resize(names.size());
      for (std::size_t c = 0; c < names.size(); ++c) fields[c].push_back(std::move(row[c]));
    }
  }
  py::list columns;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const auto& col = fields[c];
    std::vector<double> numbers(col.size());
    bool numeric = true;
    bool any = false;
    for (std::size_t i = 0; i < col.size() && numeric; ++i) {
      if (col[i].empty()) {
        numbers[i] = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      any = true;
      numeric = parse_double(col[i], numbers[i]);
    }
    if (numeric && any) {
      py::array_t<double> a(static_cast<py::ssize_t>(numbers.size()));
      std::copy(numbers.begin(), numbers.end(), a.mutable_data());
      columns.append(py::make_tuple(names[c], a));
    } else {
      columns.append(py::make_tuple(names[c], py::cast(col)));
    }
  }
  return columns;
}

}  // namespace

PYBIND11_MODULE(_arcmas, m) {
  m.doc() = "The arcmas engine; use the arcmas package, not this module.";
  arcmas::set_engine_home(locate_home());
  m.def("home", &home_dict);
  m.def("version", [] { return std::string(arcmas::build_info::version()); });
  m.def("run", &run, py::arg("scenario"), py::arg("architecture"), py::arg("overrides"), py::arg("seed"),
        py::arg("out"), py::arg("force"));
  m.def("validate_run", &validate_run);
  m.def("validate_file", &validate_file);
  m.def("validate_campaign", &validate_campaign);
  m.def("top_keys", &top_keys);
  m.def("compare", &compare);
  m.def("sweep", &sweep);
  m.def("collect", &collect);
  m.def("read_output", &read_output);
  m.def("parse_csv", &parse_csv);
}

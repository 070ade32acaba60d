#include "python.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <utility>

#include <fmt/format.h>
#include <pybind11/embed.h>

#include "arcmas/llm_reason.hpp"
#include "answering_agent.hpp"
#include "interpreter.hpp"
#include "python_schema.hpp"

namespace py = pybind11;

namespace arcmas::plugins {

namespace {

enum Reason : std::size_t { kImport, kException, kNotAMapping, kMissingKey, kWrongType, kNotFinite, kUnknownMode };

/** A JSON value as the Python value json.loads would give. */
py::object to_python(const nlohmann::json& v) {
  switch (v.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(v.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(v.get<std::int64_t>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(v.get<std::uint64_t>());
    case nlohmann::json::value_t::number_float: return py::float_(v.get<double>());
    case nlohmann::json::value_t::string: return py::str(v.get_ref<const std::string&>());
    case nlohmann::json::value_t::array: {
      py::list out;
      for (const auto& e : v) out.append(to_python(e));
      return out;
    }
    case nlohmann::json::value_t::object: {
      py::dict out;
      for (const auto& [k, e] : v.items()) out[py::str(k)] = to_python(e);
      return out;
    }
    default: return py::none();
  }
}

/** "TypeName: message" of the Python exception in @p e (no traceback: it
 *  would carry the machine's paths into the agent's log). */
std::string describe_exception(const py::error_already_set& e) {
  std::string type = "Exception";
  std::string message;
  try {
    type = py::str(e.type().attr("__name__"));
    message = py::str(e.value());
  } catch (...) {
  }
  return message.empty() ? type : type + ": " + message;
}

/** The Python type name of @p o, for messages. */
std::string type_name(const py::handle& o) { return py::str(py::type::handle_of(o).attr("__name__")); }

}  // namespace

/** The interpreter's objects of one agent. Created, used and destroyed
 *  with the interpreter lock held. */
struct __attribute__((visibility("hidden"))) PythonOperator::Python {
  py::object agent;    // the agent's object
  py::object propose;  // its bound propose
  py::object dumps;    // json.dumps, for requests given as dicts
  std::string import_error;  // the module's import failed in its own code: every poll falls through
  std::uint64_t llm_calls{0};  // host.call_llm calls during the current poll
  std::optional<std::string> fatal;  // a backend failed for good during the current poll
};

PythonOperator::PythonOperator(const sdk::Params& params, const sdk::Context& context, sdk::Host& host)
    : id_(rule::Identity::read(params, context, /*lever_b_default=*/false)),
      law_(id_.law, id_.initial_u),
      host_(host) {
  module_ = params.string("module");
  class_ = params.string("class");
  safety_override_ = params.boolean("safety_override", false);
  guard_ = params.boolean("guard", true);
  concurrent_ = params.boolean("concurrent", false);
  if (params.has("max_wall_s")) max_wall_s_ = params.positive("max_wall_s");
  constexpr std::int64_t kMaxCount = 1'000'000'000;
  const auto history_n = static_cast<std::size_t>(params.integer("history", 12, 2, kMaxCount));
  const auto oscillation_flips = static_cast<int>(params.integer("oscillation_flips", 5, 1, kMaxCount));
  try {
    poll_ = rule::PollContext(id_, history_n, oscillation_flips, safety_override_, law_.u_prev());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("python: the plant's signal format: ") + e.what());
  }

  std::filesystem::path dir = params.string("path", ".");
  // The host names the folder of the file that declares the agent
  // ("dir", schemas/context.schema.json); relative paths start there.
  if (dir.is_relative() && context.has("dir") && context.raw().at("dir").is_string())
    dir = std::filesystem::path(context.raw().at("dir").get<std::string>()) / dir;
  dir = dir.lexically_normal();
  if (!dir.has_filename() && dir.has_parent_path()) dir = dir.parent_path();  // "a/b/" -> "a/b"
  if (!std::filesystem::is_directory(dir))
    throw sdk::ParamError(params.path("path"), "no folder '" + dir.string() + "'");

  const python::InterpreterStart started = python::ensure_interpreter();
  interpreter_start_s_ = started.wall_s;

  py::gil_scoped_acquire gil;
  py_ = std::make_unique<Python>();
  try {
    load(params, dir);
  } catch (...) {
    py_.reset();  // while the lock is held
    throw;
  }
}

void PythonOperator::load(const sdk::Params& params, const std::filesystem::path& dir) {
  try {
    py::module_ sys = py::module_::import("sys");
    py::list search = sys.attr("path");
    const py::str entry(dir.string());
    if (!search.contains(entry)) search.insert(0, entry);
    py_->dumps = py::module_::import("json").attr("dumps");
  } catch (const py::error_already_set& e) {
    throw std::runtime_error("python: cannot prepare the interpreter: " + describe_exception(e));
  }

  py::object module;
  try {
    module = py::module_::import(module_.c_str());
  } catch (const py::error_already_set& e) {
    // The module itself not found is a mistake in the input; anything else
    // is the agent's own code failing, which the run survives.
    bool itself = false;
    if (e.matches(PyExc_ModuleNotFoundError)) {
      try {
        const py::object name = e.value().attr("name");
        const std::string missing = name.is_none() ? std::string() : name.cast<std::string>();
        itself = missing == module_ || module_.rfind(missing + ".", 0) == 0;
      } catch (...) {
      }
    }
    if (itself)
      throw sdk::ParamError(params.path("module"),
                            "no Python module '" + module_ + "' in " + dir.string() + " or on Python's path");
    py_->import_error = describe_exception(e);
    host_.warn(fmt::format("{}: importing '{}' failed ({}); every poll proposes the rule value", id_.name, module_,
                           py_->import_error));
    return;
  }

  if (!py::hasattr(module, class_.c_str()))
    throw sdk::ParamError(params.path("class"), "module '" + module_ + "' has no '" + class_ + "'");
  // The host as the agent sees it.
  Python* state = py_.get();
  const sdk::Host agent_host = host_;
  const std::string agent_name = id_.name;
  py::object ns = py::module_::import("types").attr("SimpleNamespace")();
  ns.attr("name") = py::str(agent_name);
  ns.attr("info") = py::cpp_function([agent_host, agent_name](const std::string& m) { agent_host.info(agent_name + ": " + m); });
  ns.attr("warn") = py::cpp_function([agent_host, agent_name](const std::string& m) { agent_host.warn(agent_name + ": " + m); });
  ns.attr("call_llm") = py::cpp_function(
      [state, agent_host](const std::string& backend, const py::object& request) -> py::dict {
        // The request as JSON text, its keys sorted as the llm operator's are,
        // so the same request hashes the same in the cassette.
        std::string text;
        if (py::isinstance<py::str>(request)) {
          text = request.cast<std::string>();
        } else {
          py::kwargs kw;
          kw["allow_nan"] = false;
          text = state->dumps(request, **kw).cast<std::string>();
        }
        try {
          text = nlohmann::json::parse(text).dump();
        } catch (const nlohmann::json::exception& e) {
          throw py::value_error(std::string("call_llm: the request is not JSON: ") + e.what());
        }
        ++state->llm_calls;
        arcmas_llm_reply2 reply{};
        std::string answer, error, hash;
        {
          py::gil_scoped_release release;  // other agents may run while the backend answers
          reply = agent_host.call_llm(backend, text);
          answer = reply.text ? reply.text : "";
          error = reply.error ? reply.error : "";
          hash = reply.request_hash ? reply.request_hash : "";
        }
        if (reply.status == ARCMAS_FATAL) {
          state->fatal = fmt::format("backend '{}' failed and the run cannot go on: {}", backend,
                                     error.empty() ? "no reason given" : error);
          throw std::runtime_error(*state->fatal);
        }
        const bool ok = reply.status == ARCMAS_OK;
        py::dict out;
        out["ok"] = ok;
        out["text"] = ok ? py::object(py::str(answer)) : py::object(py::none());
        out["error"] = ok ? py::object(py::none()) : py::object(py::str(error));
        out["reason"] = ok ? py::object(py::none()) : py::object(py::str(sdk::llm::kReasons[sdk::llm::reason_of(reply)]));
        out["attempts"] = reply.attempts;
        out["request_hash"] = hash.empty() ? py::object(py::none()) : py::object(py::str(hash));
        return out;
      },
      py::arg("backend"), py::arg("request"));

  const std::string options_key = params.has("options") ? params.path("options") : params.path("class");
  try {
    py_->agent = module.attr(class_.c_str())(to_python(params.raw().value("options", nlohmann::json::object())), ns);
  } catch (const py::error_already_set& e) {
    throw sdk::ParamError(options_key, module_ + "." + class_ + "(options, host) raised " + describe_exception(e));
  }
  if (!py::hasattr(py_->agent, "propose") || !PyCallable_Check(py_->agent.attr("propose").ptr()))
    throw sdk::ParamError(params.path("class"), module_ + "." + class_ + " has no method propose(context)");
  py_->propose = py_->agent.attr("propose");
}

PythonOperator::~PythonOperator() {
  // Python's objects go with the lock held, and not at all once the host's
  // interpreter has been finalised.
  if (!py_) return;
  if (Py_IsInitialized()) {
    py::gil_scoped_acquire gil;
    py_.reset();
  } else {
    (void)py_.release();
  }
}

nlohmann::json PythonOperator::describe() const {
  nlohmann::json d = {{"log", "every_poll"}, {"concurrent", concurrent_}, {"cv", id_.cv}};
  // Its side, envelope and request range, for `design check`.
  d.update(rule::describe_envelope(id_.law));
  return d;
}

std::optional<PythonOperator::Answer> PythonOperator::ask(std::size_t& reason, std::string& detail,
                                                          std::uint64_t& llm_calls) {
  py::gil_scoped_acquire gil;
  const auto t0 = std::chrono::steady_clock::now();
  py_->llm_calls = 0;
  py_->fatal.reset();
  std::optional<Answer> out;
  py::object answer;
  try {
    answer = py_->propose(to_python(poll_.context_json()));  // no Lever C: its values are left out
  } catch (const py::error_already_set& e) {
    reason = kException;
    detail = describe_exception(e);
  }
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  llm_calls = py_->llm_calls;
  if (py_->fatal) throw std::runtime_error(fmt::format("python '{}': {}", id_.name, *py_->fatal));
  if (max_wall_s_ && wall_s > *max_wall_s_) {
    const std::string message =
        fmt::format("agent '{}': propose() took {:.3g} s at t = {} s, more than max_wall_s {} s", id_.name, wall_s,
                    poll_.values().to_json().at("t").get<std::int64_t>(), *max_wall_s_);
    if (host_.raw() && host_.raw()->param_error) host_.raw()->param_error(host_.raw()->ctx, "max_wall_s", message.c_str());
    throw std::runtime_error(message);
  }
  if (!answer) return out;

  try {
    if (!PyDict_Check(answer.ptr()) &&
        !py::isinstance(answer, py::module_::import("collections.abc").attr("Mapping"))) {
      reason = kNotAMapping;
      detail = "propose() returned a " + type_name(answer) + ", not a mapping {u, mode, rationale}";
      return out;
    }
    for (const char* key : {"u", "mode"}) {
      if (!answer.contains(key)) {  // works on any mapping: `key in answer`
        reason = kMissingKey;
        detail = std::string("the answer has no '") + key + "'";
        return out;
      }
    }
    Answer a;
    const py::object u = answer[py::str("u")];
    const bool numeric = !PyBool_Check(u.ptr()) && (PyFloat_Check(u.ptr()) || PyLong_Check(u.ptr()) ||
                                                     (!py::isinstance<py::str>(u) && py::hasattr(u, "__float__")));
    if (!numeric) {
      reason = kWrongType;
      detail = "'u' is a " + type_name(u) + ", not a number";
      return out;
    }
    try {
      a.u = py::float_(u).cast<double>();
    } catch (const py::error_already_set& e) {
      reason = kNotFinite;
      detail = "'u' is no double: " + describe_exception(e);
      return out;
    }
    if (!std::isfinite(a.u)) {
      reason = kNotFinite;
      detail = fmt::format("'u' is {}", a.u);
      return out;
    }
    const py::object mode = answer[py::str("mode")];
    if (!py::isinstance<py::str>(mode)) {
      reason = kWrongType;
      detail = "'mode' is a " + type_name(mode) + ", not text";
      return out;
    }
    a.mode = rule::mode_code(mode.cast<std::string>());
    if (a.mode < 0) {
      reason = kUnknownMode;
      detail = "'mode' is '" + mode.cast<std::string>() + "'; expected IDLE, ACTIVE or SATURATED";
      return out;
    }
    if (answer.contains("rationale")) {
      const py::object r = answer[py::str("rationale")];
      if (py::isinstance<py::str>(r)) {
        a.rationale = r.cast<std::string>();
      } else if (!r.is_none()) {
        reason = kWrongType;
        detail = "'rationale' is a " + type_name(r) + ", not text";
        return out;
      }
    }
    out = std::move(a);
  } catch (const py::error_already_set& e) {
    // A mapping whose own methods raise.
    reason = kException;
    detail = describe_exception(e);
  }
  return out;
}

sdk::Proposal PythonOperator::propose(const sdk::Observation& obs) {
  const double y = obs[id_.cv_index];
  const double sp = id_.sp.value(obs.signals);
  if (!std::isfinite(y) || !std::isfinite(sp))
    throw std::runtime_error("python '" + id_.name + "': measurement or setpoint is not finite");

  // The rule quantities and the poll's values, as the llm operator has them.
  const rule::Step s = law_.poll(y, sp);
  const double u_rule = law_.finish(s.u_A);
  poll_.poll(obs.t_us, s, law_);
  ++polls_;

  Last L;
  L.t = obs.t_s();
  L.step = s;
  std::size_t reason = kImport;
  std::string detail;
  if (py_->import_error.empty()) {
    L.answer = ask(reason, detail, L.llm_calls);
  } else {
    detail = py_->import_error;
  }
  llm_calls_ += L.llm_calls;

  double u = u_rule;
  int mode = s.mode;
  if (L.answer) {
    u = law_.finish(L.answer->u);  // the same shaping as a native agent's request
    L.u_answered = u;
    mode = L.answer->mode;
    poll_.answered(mode);
  } else {
    L.fallback = true;
    L.reason = reason;
    L.error = detail;
    ++fallthroughs_;
    ++by_reason_[reason];
    host_.warn(fmt::format("{}: t = {} s: no usable answer from {}.{} ({}: {}); proposing the rule value {}",
                           id_.name, obs.t_us / kMicrosPerSecond, module_, class_, kReasons[reason], detail, u_rule));
  }

  // The guard of a safety override, and the request sent, as for an llm agent.
  rule::Request request{u, mode};
  if (rule::guard(safety_override_ && guard_, id_, host_, obs.t_us, {u_rule, s.mode}, request,
                  [](double v) { return v; })) {
    L.guard_applied = true;
    ++guard_overrides_;
  }
  L.u_request = request.u;
  last_ = std::move(L);
  return rule::send(law_, poll_, y, request);
}

void PythonOperator::applied(SimTime, double u_applied) { law_.track(u_applied); }

nlohmann::json PythonOperator::record() const {
  const auto& L = last_;
  nlohmann::json r = rule::poll_record(L, L.reason ? kReasons[*L.reason] : nullptr);
  r["u"] = L.answer ? nlohmann::json(L.answer->u) : nlohmann::json(nullptr);
  r["llm_calls"] = L.llm_calls;
  return r;
}

nlohmann::json PythonOperator::counters() const {
  nlohmann::json c = {{"python_polls", polls_},
                      {"python_fallthroughs", fallthroughs_},
                      {"python_guard_overrides", guard_overrides_},
                      {"python_llm_calls", llm_calls_}};
  // Every reason, zero included: the same keys in every run, adding up to
  // python_fallthroughs.
  for (std::size_t i = 0; i < kReasons.size(); ++i)
    c[std::string("python_fallthroughs_") + kReasons[i]] = by_reason_[i];
  return c;
}

}  // namespace arcmas::plugins

ARCMAS_PLUGIN(arcmas::plugins::PythonOperator, "python", "0.1.0", python_param_schema)

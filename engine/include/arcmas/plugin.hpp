/**
 * @file plugin.hpp
 * @brief Header-only C++ SDK: write a plain class, add one macro.
 *
 * @code
 *   class MyOperator : public arcmas::sdk::Operator {
 *    public:
 *     MyOperator(const arcmas::sdk::Params& p, const arcmas::sdk::Context& c, arcmas::sdk::Host& h);
 *     arcmas::sdk::Proposal propose(const arcmas::sdk::Observation& obs) override;
 *   };
 *   ARCMAS_PLUGIN(MyOperator, "my_operator", "1.0.0", my_schema_json)
 * @endcode
 *
 * The macro defines the one exported entry point. The trampolines below turn
 * every exception into a status (nothing throws across C), a ParamError
 * into a host->param_error call, and keep the strings the ABI hands back
 * alive until the next call on the same instance.
 */
#pragma once

#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/abi.h"
#include "arcmas/context.hpp"
#include "arcmas/llm_reason.hpp"
#include "arcmas/params.hpp"
#include "arcmas/time.hpp"

namespace arcmas::sdk {

/** The host's services, as a plugin sees them. */
class Host {
 public:
  explicit Host(const arcmas_host* host) : host_(host) {}
  void log(arcmas_log_level level, const std::string& message) const {
    if (host_ && host_->log) host_->log(host_->ctx, level, message.c_str());
  }
  void info(const std::string& m) const { log(ARCMAS_LOG_INFO, m); }
  void warn(const std::string& m) const { log(ARCMAS_LOG_WARN, m); }
  /** Call the LLM backend @p backend; the reply's strings live until the
   *  next call. A failed reply always carries its reason as a code (see
   *  llm::reason_of): the host's, or, from a host that predates the codes,
   *  the reason its error text names. @p flags are ARCMAS_LLM_CALL_* bits
   *  (ARCMAS_LLM_CALL_HASH_UNREAD from a caller that never reads the
   *  reply's request_hash); a host that predates them ignores them. */
  arcmas_llm_reply2 call_llm(const std::string& backend, const std::string& request_json,
                             uint32_t flags = 0) const {
    arcmas_llm_reply2 reply{static_cast<uint32_t>(sizeof(arcmas_llm_reply2)),
                            ARCMAS_ERROR,
                            ARCMAS_LLM_REASON_TRANSPORT,
                            nullptr,
                            "host offers no LLM backends",
                            0.0,
                            0,
                            nullptr,
                            nullptr,
                            0.0,
                            -1,
                            -1,
                            flags};
    if (host_ && ARCMAS_HOST_HAS(host_, call_llm2)) {
      reply.reason = ARCMAS_LLM_REASON_NONE;
      host_->call_llm2(host_->ctx, backend.c_str(), request_json.c_str(), &reply);
    } else if (host_ && host_->call_llm) {
      arcmas_llm_reply old{ARCMAS_ERROR, nullptr, "host offers no LLM backends", 0.0, 0, nullptr};
      host_->call_llm(host_->ctx, backend.c_str(), request_json.c_str(), &old);
      reply.status = old.status;
      reply.reason = ARCMAS_LLM_REASON_NONE;
      reply.text = old.text;
      reply.error = old.error;
      reply.latency_s = old.latency_s;
      reply.attempts = old.attempts;
      reply.request_hash = old.request_hash;
    }
    if (reply.status == ARCMAS_OK)
      reply.reason = ARCMAS_LLM_REASON_NONE;
    else if (reply.status == ARCMAS_ERROR)
      reply.reason = llm::code_of(llm::reason_of(reply));
    return reply;
  }
  const arcmas_host* raw() const { return host_; }

 private:
  const arcmas_host* host_;
};

/* ---- interfaces a plugin class implements -------------------------------- */

class Plant {
 public:
  static constexpr arcmas_kind kKind = ARCMAS_KIND_PLANT;
  virtual ~Plant() = default;
  /** {"states":[{"name","unit"}], "inputs":[...], "disturbances":[{"name","unit","nominal"}]};
   *  a state may add "guess", "scale", "min", "max"; an input "min" and
   *  "max" (its range, which the host clips every command to) and
   *  "nominal" (its command when the scenario gives no initial value);
   *  and the plant "steady_state": false (see abi.h). */
  virtual nlohmann::json describe() const = 0;
  virtual void derivatives(double t, const double* x, const double* u, const double* d,
                           double* dxdt) = 0;
  /** Override to supply an analytic Jacobian, laid out as in abi.h. The
   *  override itself is the signal: only then does the vtable get a Jacobian
   *  pointer (see has_analytic_jacobian). Return false if it cannot be had
   *  at this point; the call then fails. */
  virtual bool jacobian(double /*t*/, const double* /*x*/, const double* /*u*/,
                        const double* /*d*/, double* /*jac*/) {
    return false;
  }
  /* The optional growth of abi.h (outputs, events, a plant that steps
   * itself): as for jacobian, only an override puts the pointer in the
   * vtable, so a plant that overrides none of them is what it was. */
  /** Values of describe()'s "outputs", in order. */
  virtual void outputs(double /*t*/, const double* /*x*/, const double* /*u*/,
                       const double* /*d*/, double* /*y*/) {}
  /** describe()'s "event_indicators" values. */
  virtual void event_indicators(double /*t*/, const double* /*x*/, const double* /*u*/,
                                const double* /*d*/, double* /*z*/) {}
  /** Handle an event at t (see abi.h); may reset x in place. */
  virtual arcmas_plant_event event_update(double /*t*/, double* /*x*/, const double* /*u*/,
                                          const double* /*d*/) {
    return arcmas_plant_event{0, 0, 0.0, 0};
  }
  /** Advance from t to t + h (describe() "stepping": "self"). */
  virtual void do_step(double /*t*/, double /*h*/, double* /*x*/, const double* /*u*/,
                       const double* /*d*/) {
    throw std::runtime_error("this plant does not step itself");
  }
  /** A step of the host's solver was accepted at t (describe()
   *  "completed_steps": true; see abi.h). */
  virtual arcmas_plant_step completed_step(double /*t*/, const double* /*x*/, const double* /*u*/,
                                           const double* /*d*/) {
    return arcmas_plant_step{0, 0};
  }
};

/** Whether plant class @p T supplies an analytic Jacobian, i.e. declares (or
 *  inherits from a class between it and Plant) an override of
 *  Plant::jacobian: a member function inherited from Plant itself has the
 *  type "pointer to member of Plant". Decided at compile time because the
 *  vtable is one static table per class. */
template <class T>
inline constexpr bool has_analytic_jacobian =
    !std::is_same_v<decltype(&T::jacobian), decltype(&Plant::jacobian)>;

/** Whether plant class @p T overrides each optional function of the plant
 *  vtable's growth (decided as has_analytic_jacobian is). */
template <class T>
inline constexpr bool has_outputs = !std::is_same_v<decltype(&T::outputs), decltype(&Plant::outputs)>;
template <class T>
inline constexpr bool has_event_indicators =
    !std::is_same_v<decltype(&T::event_indicators), decltype(&Plant::event_indicators)>;
template <class T>
inline constexpr bool has_event_update =
    !std::is_same_v<decltype(&T::event_update), decltype(&Plant::event_update)>;
template <class T>
inline constexpr bool has_do_step = !std::is_same_v<decltype(&T::do_step), decltype(&Plant::do_step)>;
template <class T>
inline constexpr bool has_completed_step =
    !std::is_same_v<decltype(&T::completed_step), decltype(&Plant::completed_step)>;

struct Observation {
  SimTime t_us;
  const double* signals;
  std::size_t n_signals;
  double operator[](std::size_t i) const { return signals[i]; }
  double t_s() const { return to_seconds(t_us); }
};

struct Proposal {
  double u{0.0};
  int mode{-1};
  const char* mode_name{nullptr};  ///< static storage, or valid until the next call
};

class Operator {
 public:
  static constexpr arcmas_kind kKind = ARCMAS_KIND_OPERATOR;
  virtual ~Operator() = default;
  virtual nlohmann::json describe() const { return nlohmann::json::object(); }
  virtual Proposal propose(const Observation& obs) = 0;
  /** The MV value applied after selection and clip (before the lag). */
  virtual void applied(SimTime /*t_us*/, double /*u_applied*/) {}
  /** Extra fields for the agent's log line. */
  virtual nlohmann::json record() const { return nlohmann::json::object(); }
  /** record() as one line of JSON text. Override to write it directly when
   *  records are frequent: building a JSON document costs microseconds. */
  virtual std::string record_text() const { return record().dump(); }
  /** record_text() written into @p out (empty, its memory kept from the
   *  last record). Override to append to it, and a record allocates
   *  nothing once @p out has grown to its size. */
  virtual void write_record(std::string& out) const { out = record_text(); }
  /** Run totals {name: number}; the host sums them over agents into the metrics. */
  virtual nlohmann::json counters() const { return nlohmann::json::object(); }
};

struct ArbitrationInput {
  SimTime t_us;
  const double* proposals;
  std::size_t n_proposals;
  const double* signals;
  std::size_t n_signals;
};

struct ArbitrationOutput {
  double* mv;
  int32_t* winner;  ///< per MV: the element whose request reaches the MV
  std::size_t n_mv;
  /** Per MV: the conditioning stage (an element named in describe()'s
   *  "conditioning") that changed the value, -1 for none; all -1 on entry.
   *  May be null (then there is nothing to report). */
  int32_t* conditioned{nullptr};
};

class Orchestrator {
 public:
  static constexpr arcmas_kind kKind = ARCMAS_KIND_ORCHESTRATOR;
  virtual ~Orchestrator() = default;
  /** {"elements":[names]}: everything that may win an MV; optionally
   *  "conditioning":[names], those elements that only shape a value. */
  virtual nlohmann::json describe() const = 0;
  virtual void arbitrate(const ArbitrationInput& in, ArbitrationOutput& out) = 0;
  virtual nlohmann::json record() const { return nlohmann::json::object(); }
  /** As Operator::record_text(). */
  virtual std::string record_text() const { return record().dump(); }
  /** As Operator::write_record(). */
  virtual void write_record(std::string& out) const { out = record_text(); }
  /** Override, together with set_tunables(), to let a supervisor change
   *  parameters: {"tunables":[{"name","unit","min","max","value",
   *  "description"}]} as in abi.h. The override itself is the signal: only
   *  then does the vtable get the two pointers (see has_tunables). */
  virtual nlohmann::json tunables() const { return {{"tunables", nlohmann::json::array()}}; }
  /** Apply @p update ({name: number}) all or nothing. Reject it by throwing
   *  TunableError, leaving every parameter as it was; the trampoline turns
   *  that into ARCMAS_BAD_PARAM with the reason in last_error. Called only
   *  between arbitrations. */
  virtual void set_tunables(const nlohmann::json& /*update*/) {}
};

/** A supervisor's update that set_tunables() refuses; what() is the reason. */
class TunableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/** Whether orchestrator class @p T declares tunables, i.e. overrides
 *  Orchestrator::tunables (as has_analytic_jacobian for plants). */
template <class T>
inline constexpr bool has_tunables =
    !std::is_same_v<decltype(&T::tunables), decltype(&Orchestrator::tunables)>;

class Controller {
 public:
  static constexpr arcmas_kind kKind = ARCMAS_KIND_CONTROLLER;
  virtual ~Controller() = default;
  virtual nlohmann::json describe() const = 0;
  virtual void step(const ArbitrationInput& in, ArbitrationOutput& out) = 0;
  virtual nlohmann::json record() const { return nlohmann::json::object(); }
  /** As Operator::record_text(). */
  virtual std::string record_text() const { return record().dump(); }
  /** As Operator::write_record(). */
  virtual void write_record(std::string& out) const { out = record_text(); }
  /** Run totals {name: number}; they reach metrics.json. */
  virtual nlohmann::json counters() const { return nlohmann::json::object(); }
  /** Whether the last step gets a line of its own in controller.jsonl.
   *  The host writes that file only for a controller that overrides this. */
  virtual bool log_step() const { return false; }
};

/**
 * A supervisor: at every tick it reads the host's snapshot
 * (schemas/supervisor_snapshot.schema.json) and answers with parameters for
 * the orchestrator's tunables, or keeps those in force. It has no path to an
 * MV; the orchestrator bounds what it is given.
 */
class Supervisor {
 public:
  static constexpr arcmas_kind kKind = ARCMAS_KIND_SUPERVISOR;
  virtual ~Supervisor() = default;
  /** The answer to one tick: propose() or keep() below. */
  virtual nlohmann::json tick(SimTime t_us, const nlohmann::json& snapshot) = 0;
  /** Extra fields for the tick's line in supervisor.jsonl. */
  virtual nlohmann::json record() const { return nlohmann::json::object(); }
  /** As Operator::record_text(). */
  virtual std::string record_text() const { return record().dump(); }
  /** As Operator::write_record(). */
  virtual void write_record(std::string& out) const { out = record_text(); }
  /** Run totals {name: number}; they reach metrics.json. */
  virtual nlohmann::json counters() const { return nlohmann::json::object(); }

  /** An answer proposing @p parameters ({name: number}) for regime @p regime. */
  static nlohmann::json propose(const std::string& regime, nlohmann::json parameters, const std::string& rationale) {
    return {{"regime", regime}, {"parameters", std::move(parameters)}, {"rationale", rationale}};
  }
  /** An answer keeping the parameters in force (a fall-through). */
  static nlohmann::json keep(const std::string& reason) { return {{"keep", true}, {"reason", reason}}; }
};

class LlmBackend {
 public:
  static constexpr arcmas_kind kKind = ARCMAS_KIND_LLM;
  virtual ~LlmBackend() = default;
  struct Reply {
    bool ok{false};
    bool fatal{false};  ///< stop the run (e.g. a replay miss), not a fall-through
    std::string text;
    std::string error;
    /** Why it failed (when !ok and !fatal); crosses the ABI as a code.
     *  Left empty, the host reads the reason from @c error's text. */
    std::optional<llm::Reason> reason;
    double latency_s{0.0};
    unsigned attempts{1};
    std::string endpoint;      ///< the base URL that answered, for a backend with endpoints
    double queue_wait_s{0.0};  ///< wall time spent waiting for a free slot before the request was sent
    /** The prompt's tokens and, of them, those the server's prompt cache
     *  answered, where its reply says (llm/http.hpp reads both); the host
     *  records them beside the call, never as part of its result. */
    std::optional<std::int64_t> prompt_tokens, cached_tokens;
  };
  /** Must be safe to call from several threads at once. */
  virtual Reply complete(const std::string& request_json) = 0;
};

/* ---- the trampolines -------------------------------------------------- */

namespace detail {

template <class T>
struct Instance {
  explicit Instance(const arcmas_host* h) : host(h) {}
  Host host;  // outlives the object, so a plugin may keep a reference to it
  std::unique_ptr<T> object;
  std::string last_error;
  std::string describe_buf;
  std::string record_buf;
  std::vector<int32_t> conditioned_buf;  // orchestrators and controllers
  std::string tunables_buf;              // orchestrators
  std::string answer_buf;                // supervisors
};

template <class T>
Instance<T>* as(arcmas_instance h) {
  return static_cast<Instance<T>*>(h);
}

template <class T, class F>
int32_t guarded(arcmas_instance h, F&& f) noexcept {
  auto* inst = as<T>(h);
  try {
    f(*inst);
    return ARCMAS_OK;
  } catch (const std::exception& e) {
    inst->last_error = e.what();
  } catch (...) {
    inst->last_error = "unknown exception";
  }
  return ARCMAS_ERROR;
}

// The text of a JSON-producing member, "{}" (and last_error set) if it throws.
template <class T, class F>
const char* json_into(arcmas_instance h, std::string& buffer, F&& f) noexcept {
  auto* inst = as<T>(h);
  try {
    buffer = f(*inst->object).dump();
  } catch (const std::exception& e) {
    inst->last_error = e.what();
    buffer = "{}";
  } catch (...) {
    inst->last_error = "unknown exception";
    buffer = "{}";
  }
  return buffer.c_str();
}

template <class T>
const char* describe_into(arcmas_instance h) noexcept {
  return json_into<T>(h, as<T>(h)->describe_buf, [](T& o) { return o.describe(); });
}

template <class T>
const char* counters_into(arcmas_instance h) noexcept {
  return json_into<T>(h, as<T>(h)->record_buf, [](T& o) { return o.counters(); });
}

template <class T>
const char* record_into(arcmas_instance h) noexcept {
  auto* inst = as<T>(h);
  try {
    inst->record_buf.clear();
    inst->object->write_record(inst->record_buf);
  } catch (const std::exception& e) {
    inst->last_error = e.what();
    inst->record_buf = "{}";
  } catch (...) {
    inst->last_error = "unknown exception";
    inst->record_buf = "{}";
  }
  return inst->record_buf.c_str();
}

template <class T>
arcmas_instance create(const arcmas_host* host, const char* params_json,
                       const char* context_json) noexcept {
  Host h(host);
  try {
    auto params = nlohmann::json::parse(params_json ? params_json : "{}");
    auto context = nlohmann::json::parse(context_json ? context_json : "{}");
    auto inst = std::make_unique<Instance<T>>(host);
    inst->object = std::make_unique<T>(Params(std::move(params)), Context(std::move(context)), inst->host);
    return inst.release();
  } catch (const ParamError& e) {
    if (host && host->param_error) host->param_error(host->ctx, e.key().c_str(), e.what());
  } catch (const std::exception& e) {
    h.log(ARCMAS_LOG_ERROR, e.what());
  } catch (...) {
    h.log(ARCMAS_LOG_ERROR, "unknown exception while creating the plugin");
  }
  return nullptr;
}

template <class T>
void destroy(arcmas_instance h) noexcept {
  delete as<T>(h);
}

template <class T>
const char* last_error(arcmas_instance h) noexcept {
  return h ? as<T>(h)->last_error.c_str() : "no instance";
}

template <class T>
struct VTable;

template <class T>
  requires std::is_base_of_v<Plant, T>
struct VTable<T> {
  static int32_t derivatives(arcmas_instance h, double t, const double* x, const double* u,
                             const double* d, double* dx) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) { i.object->derivatives(t, x, u, d, dx); });
  }
  static int32_t jacobian(arcmas_instance h, double t, const double* x, const double* u,
                          const double* d, double* jac) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) {
      if (!i.object->jacobian(t, x, u, d, jac)) throw std::runtime_error("no analytic Jacobian");
    });
  }
  static int32_t outputs(arcmas_instance h, double t, const double* x, const double* u,
                         const double* d, double* y) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) { i.object->outputs(t, x, u, d, y); });
  }
  static int32_t event_indicators(arcmas_instance h, double t, const double* x, const double* u,
                                  const double* d, double* z) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) { i.object->event_indicators(t, x, u, d, z); });
  }
  static int32_t event_update(arcmas_instance h, double t, double* x, const double* u,
                              const double* d, arcmas_plant_event* ev) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) { *ev = i.object->event_update(t, x, u, d); });
  }
  static int32_t do_step(arcmas_instance h, double t, double step, double* x, const double* u,
                         const double* d) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) { i.object->do_step(t, step, x, u, d); });
  }
  static int32_t completed_step(arcmas_instance h, double t, const double* x, const double* u,
                                const double* d, arcmas_plant_step* step) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) { *step = i.object->completed_step(t, x, u, d); });
  }
  static inline const arcmas_plant_vtable table{
      &describe_into<T>,
      &derivatives,
      has_analytic_jacobian<T> ? &jacobian : nullptr,
      has_outputs<T> ? &outputs : nullptr,
      has_event_indicators<T> ? &event_indicators : nullptr,
      has_event_update<T> ? &event_update : nullptr,
      has_do_step<T> ? &do_step : nullptr,
      has_completed_step<T> ? &completed_step : nullptr};
};

template <class T>
  requires std::is_base_of_v<Operator, T>
struct VTable<T> {
  static int32_t propose(arcmas_instance h, const arcmas_observation* obs,
                         arcmas_proposal* out) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) {
      Proposal p = i.object->propose(Observation{obs->t_us, obs->signals, obs->n_signals});
      out->u = p.u;
      out->mode = p.mode;
      out->mode_name = p.mode_name;
    });
  }
  static int32_t applied(arcmas_instance h, int64_t t_us, double u) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) { i.object->applied(t_us, u); });
  }
  static inline const arcmas_operator_vtable table{&describe_into<T>, &propose, &applied,
                                                   &record_into<T>, &counters_into<T>};
};

/** The conditioning stages of the last arbitration or step, per MV. */
template <class T>
int32_t conditioned_into(arcmas_instance h, int32_t* stage, size_t n_mv) noexcept {
  const auto& buf = as<T>(h)->conditioned_buf;
  for (size_t m = 0; m < n_mv; ++m) stage[m] = m < buf.size() ? buf[m] : -1;
  return ARCMAS_OK;
}

inline ArbitrationInput to_cpp(const arcmas_arbitration_input* in) {
  return {in->t_us, in->proposals, in->n_proposals, in->signals, in->n_signals};
}

template <class T>
  requires std::is_base_of_v<Orchestrator, T>
struct VTable<T> {
  static int32_t arbitrate(arcmas_instance h, const arcmas_arbitration_input* in,
                           arcmas_arbitration_output* out) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) {
      i.conditioned_buf.assign(out->n_mv, -1);
      ArbitrationOutput o{out->mv, out->winner, out->n_mv, i.conditioned_buf.data()};
      i.object->arbitrate(to_cpp(in), o);
    });
  }
  static const char* tunables(arcmas_instance h) noexcept {
    return json_into<T>(h, as<T>(h)->tunables_buf, [](T& o) { return o.tunables(); });
  }
  static int32_t set_tunables(arcmas_instance h, const char* update_json) noexcept {
    auto* inst = as<T>(h);
    try {
      nlohmann::json update;
      try {
        update = nlohmann::json::parse(update_json ? update_json : "");
      } catch (const nlohmann::json::exception& e) {
        throw TunableError(std::string("the update is not valid JSON: ") + e.what());
      }
      inst->object->set_tunables(update);
      return ARCMAS_OK;
    } catch (const TunableError& e) {
      inst->last_error = e.what();
      return ARCMAS_BAD_PARAM;
    } catch (const std::exception& e) {
      inst->last_error = e.what();
    } catch (...) {
      inst->last_error = "unknown exception";
    }
    return ARCMAS_ERROR;
  }
  static_assert(has_tunables<T> ==
                    !std::is_same_v<decltype(&T::set_tunables), decltype(&Orchestrator::set_tunables)>,
                "an orchestrator overrides tunables() and set_tunables() together");
  static inline const arcmas_orchestrator_vtable table{
      &describe_into<T>, &arbitrate, &record_into<T>, &conditioned_into<T>,
      has_tunables<T> ? &tunables : nullptr, has_tunables<T> ? &set_tunables : nullptr};
};

template <class T>
  requires std::is_base_of_v<Controller, T>
struct VTable<T> {
  static int32_t step(arcmas_instance h, const arcmas_arbitration_input* in,
                      arcmas_arbitration_output* out) noexcept {
    return guarded<T>(h, [&](Instance<T>& i) {
      i.conditioned_buf.assign(out->n_mv, -1);
      ArbitrationOutput o{out->mv, out->winner, out->n_mv, i.conditioned_buf.data()};
      i.object->step(to_cpp(in), o);
    });
  }
  static int32_t log_step(arcmas_instance h) noexcept {
    try {
      return as<T>(h)->object->log_step() ? 1 : 0;
    } catch (...) {
      return 0;
    }
  }
  static constexpr bool kLogs = !std::is_same_v<decltype(&T::log_step), decltype(&Controller::log_step)>;
  static inline const arcmas_controller_vtable table{&describe_into<T>, &step, &record_into<T>,
                                                     &conditioned_into<T>, &counters_into<T>,
                                                     kLogs ? &log_step : nullptr};
};

template <class T>
  requires std::is_base_of_v<Supervisor, T>
struct VTable<T> {
  static int32_t tick(arcmas_instance h, int64_t t_us, const char* snapshot, const char** answer) noexcept {
    *answer = nullptr;
    const int32_t status = guarded<T>(h, [&](Instance<T>& i) {
      const auto snap = nlohmann::json::parse(snapshot ? snapshot : "{}");
      i.answer_buf = i.object->tick(t_us, snap).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    });
    if (status == ARCMAS_OK) *answer = as<T>(h)->answer_buf.c_str();
    return status;
  }
  static inline const arcmas_supervisor_vtable table{&tick, &record_into<T>, &counters_into<T>};
};

template <class T>
  requires std::is_base_of_v<LlmBackend, T>
struct VTable<T> {
  // One backend instance serves several agent threads at once, so the
  // reply's strings live in storage of the calling thread.
  struct Filled {
    int32_t status{ARCMAS_ERROR};
    int32_t reason{ARCMAS_LLM_REASON_NONE};
    double latency_s{0.0};
    unsigned attempts{0};
    double queue_wait_s{0.0};
    std::int64_t prompt_tokens{-1}, cached_tokens{-1};
  };
  static Filled run(arcmas_instance h, const char* request, std::string& text, std::string& error,
                    std::string* endpoint = nullptr) noexcept {
    auto* inst = as<T>(h);
    Filled f;
    try {
      auto r = inst->object->complete(request ? request : "");
      text = std::move(r.text);
      error = std::move(r.error);
      f.status = r.ok ? ARCMAS_OK : (r.fatal ? ARCMAS_FATAL : ARCMAS_ERROR);
      if (f.status == ARCMAS_ERROR && r.reason) f.reason = llm::code_of(*r.reason);
      f.latency_s = r.latency_s;
      f.attempts = r.attempts;
      f.queue_wait_s = r.queue_wait_s;
      if (endpoint) *endpoint = std::move(r.endpoint);
      if (r.prompt_tokens && *r.prompt_tokens >= 0) f.prompt_tokens = *r.prompt_tokens;
      if (r.cached_tokens && *r.cached_tokens >= 0) f.cached_tokens = *r.cached_tokens;
    } catch (const std::exception& e) {
      text.clear();
      error = e.what();
    } catch (...) {
      text.clear();
      error = "unknown exception in the backend";
    }
    return f;
  }
  static int32_t complete(arcmas_instance h, const char* request, arcmas_llm_reply* out) noexcept {
    thread_local std::string text, error;
    const Filled f = run(h, request, text, error);
    // A host that reads only the text must read the reason the code gives.
    if (auto reason = llm::reason_of_code(f.reason)) {
      try {
        error = llm::error_text_for(*reason, error);
      } catch (...) {
      }
    }
    out->status = f.status;
    out->latency_s = f.latency_s;
    out->attempts = f.attempts;
    out->text = text.c_str();
    out->error = error.c_str();
    return out->status;
  }
  static int32_t complete2(arcmas_instance h, const char* request, arcmas_llm_reply2* out) noexcept {
    // A caller's reply smaller than the first layout is not a reply2 at
    // all; the members appended later are written where its size has them.
    if (out->struct_size < ARCMAS_LLM_REPLY2_FIRST_SIZE) return ARCMAS_ERROR;
    thread_local std::string text, error, endpoint;
    endpoint.clear();
    const Filled f = run(h, request, text, error, &endpoint);
    out->status = f.status;
    out->reason = f.reason;
    out->latency_s = f.latency_s;
    out->attempts = f.attempts;
    out->text = text.c_str();
    out->error = error.c_str();
    if (ARCMAS_LLM_REPLY2_HAS(out->struct_size, endpoint)) out->endpoint = endpoint.c_str();
    if (ARCMAS_LLM_REPLY2_HAS(out->struct_size, queue_wait_s)) out->queue_wait_s = f.queue_wait_s;
    if (ARCMAS_LLM_REPLY2_HAS(out->struct_size, prompt_tokens)) out->prompt_tokens = f.prompt_tokens;
    if (ARCMAS_LLM_REPLY2_HAS(out->struct_size, cached_tokens)) out->cached_tokens = f.cached_tokens;
    return out->status;
  }
  static inline const arcmas_llm_vtable table{&complete, &complete2};
};

template <class T>
arcmas_plugin_descriptor make_descriptor(const char* name, const char* version,
                                         const char* schema) {
  return arcmas_plugin_descriptor{ARCMAS_ABI_VERSION,
                                  static_cast<uint32_t>(sizeof(arcmas_plugin_descriptor)),
                                  static_cast<uint32_t>(T::kKind),
                                  name,
                                  version,
                                  schema,
                                  &create<T>,
                                  &destroy<T>,
                                  &last_error<T>,
                                  &VTable<T>::table,
                                  static_cast<uint32_t>(sizeof(VTable<T>::table))};
}

}  // namespace detail
}  // namespace arcmas::sdk

/* arcmas_add_plugin(... KIND <kind> ...) defines ARCMAS_PLUGIN_KIND as the
 * arcmas_kind it names, so that a class of another kind fails to compile. */
#ifdef ARCMAS_PLUGIN_KIND
#define ARCMAS_DETAIL_CHECK_KIND(Class)                 \
  static_assert((Class::kKind) == (ARCMAS_PLUGIN_KIND), \
                "the plugin class is not of the KIND given to arcmas_add_plugin");
#else
#define ARCMAS_DETAIL_CHECK_KIND(Class)
#endif

/** Export @p Class as the plugin @p name. @p schema is the JSON Schema of its
 *  params (a string literal or a constant; nullptr for none). */
#define ARCMAS_PLUGIN(Class, name, version, schema)                                    \
  ARCMAS_DETAIL_CHECK_KIND(Class)                                                      \
  extern "C" ARCMAS_EXPORT const arcmas_plugin_descriptor* arcmas_plugin_entry(void) { \
    static const arcmas_plugin_descriptor descriptor =                                 \
        ::arcmas::sdk::detail::make_descriptor<Class>(name, version, schema);          \
    return &descriptor;                                                                \
  }

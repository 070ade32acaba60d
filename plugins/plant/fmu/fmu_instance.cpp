#include "fmu_instance.hpp"

#include <dlfcn.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <sstream>

#include "fmi2_functions.h"
#include "fmi3_functions.h"

namespace arcmas::plugins::fmu {

namespace {

/** A shared object held open for the life of the instance. */
class Library {
 public:
  explicit Library(const std::filesystem::path& path) : path_(path.string()) {
    if (!std::filesystem::is_regular_file(path))
      throw BinaryError("the FMU has no binary for this platform: " + path.filename().string() + " not found under " +
                        path.parent_path().filename().string() + "/ (binaries/" +
                        path.parent_path().filename().string() + ")");
    handle_ = dlopen(path_.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle_) {
      const char* why = dlerror();
      throw BinaryError("the FMU's binary cannot be loaded: " + std::string(why ? why : "unknown reason"));
    }
  }
  ~Library() {
    if (handle_) dlclose(handle_);
  }
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;

  template <class F>
  F* symbol(const char* name) const {
    dlerror();
    void* p = dlsym(handle_, name);
    if (!p)
      throw BinaryError(std::string("the FMU's binary lacks the FMI function ") + name +
                        " (binaries/.../" + std::filesystem::path(path_).filename().string() + ")");
    return reinterpret_cast<F*>(p);
  }

 private:
  std::string path_;
  void* handle_{nullptr};
};

const char* status_name(int s) {
  switch (s) {
    case 0: return "OK";
    case 1: return "Warning";
    case 2: return "Discard";
    case 3: return "Error";
    case 4: return "Fatal";
    case 5: return "Pending";
    default: return "an unknown status";
  }
}

int level_of(int status) {
  if (status == 0) return 1;  // info
  if (status == 1) return 2;  // warn
  return 3;                   // error
}

/** What the FMU's callbacks reach: the sink and the last message, which an
 *  error report quotes. */
struct Environment {
  LogSink sink;
  std::string model;
  std::string last_message;
  void message(int status, const char* category, const std::string& text) {
    last_message = text;
    if (sink)
      sink(level_of(status), "FMU '" + model + "'" + (category && *category ? std::string(" [") + category + "]" : "") +
                                 ": " + text);
  }
};

std::string file_uri(const std::filesystem::path& p) {
  // Our own folders hold no characters that need escaping in a file URI
  // but these; an FMU folder name is ours (mkdtemp).
  std::string out = "file://";
  for (char c : p.string()) {
    if (c == ' ') out += "%20";
    else if (c == '%') out += "%25";
    else out += c;
  }
  return out;
}

/** What one FMI call returned, and which function it was: the name an
 *  error message quotes. */
struct Status {
  int code;
  const char* function;
};

/** One FMI function: its name, which the lookup and error messages use,
 *  and the pointer the lookup found. Calling it gives the Status. */
template <class F>
struct Function {
  const char* name;
  F* f{nullptr};
  void bind(const Library& lib) { f = lib.symbol<F>(name); }
  template <class... A>
  Status operator()(A... a) const {
    return {static_cast<int>(f(a...)), name};
  }
};

/** Look up @p fns in @p lib, in this order: the first one missing is the one
 *  the error names. */
template <class... F>
void bind_all(const Library& lib, F&... fns) {
  (fns.bind(lib), ...);
}

/** What one round of the discrete-state update answered. */
struct DiscreteUpdate {
  bool again{true};
  bool terminate{false};
  bool nominals_changed{false};
  bool values_changed{false};
  bool next_time_defined{false};
  double next_time{0.0};
};

/* ---- FMI 2.0 --------------------------------------------------------------- */

void fmi2_logger(fmi2ComponentEnvironment env, fmi2String, fmi2Status status, fmi2String category,
                 fmi2String message, ...) {
  if (!env || !message) return;
  va_list args;
  va_start(args, message);
  char buf[2048];
  std::vsnprintf(buf, sizeof buf, message, args);
  va_end(args);
  try {
    static_cast<Environment*>(env)->message(status, category, buf);
  } catch (...) {  // nothing may throw into the FMU
  }
}

void* fmi2_calloc(size_t n, size_t size) { return std::calloc(n, size); }
void fmi2_free(void* p) { std::free(p); }

/** The FMI 2.0 functions, each call in the shape Instance expects. */
struct Fmi2Calls {
  using Handle = fmi2Component;
  static constexpr FmiVersion version = FmiVersion::v2;
  static constexpr const char* instantiate_name = "fmi2Instantiate";
  static constexpr const char* token_name = "guid";

  Function<fmi2InstantiateTYPE> instantiate_fn{"fmi2Instantiate"};
  Function<fmi2FreeInstanceTYPE> free_instance{"fmi2FreeInstance"};
  Function<fmi2SetupExperimentTYPE> setup_experiment{"fmi2SetupExperiment"};
  Function<fmi2EnterInitializationModeTYPE> enter_initialization_mode_fn{"fmi2EnterInitializationMode"};
  Function<fmi2ExitInitializationModeTYPE> exit_initialization_mode{"fmi2ExitInitializationMode"};
  Function<fmi2TerminateTYPE> terminate{"fmi2Terminate"};
  Function<fmi2GetRealTYPE> get_real_fn{"fmi2GetReal"};
  Function<fmi2SetRealTYPE> set_real_fn{"fmi2SetReal"};
  Function<fmi2SetIntegerTYPE> set_integer_fn{"fmi2SetInteger"};
  Function<fmi2SetBooleanTYPE> set_boolean_fn{"fmi2SetBoolean"};
  Function<fmi2EnterEventModeTYPE> enter_event_mode{"fmi2EnterEventMode"};
  Function<fmi2NewDiscreteStatesTYPE> update_discrete_states_fn{"fmi2NewDiscreteStates"};
  Function<fmi2EnterContinuousTimeModeTYPE> enter_continuous_time_mode{"fmi2EnterContinuousTimeMode"};
  Function<fmi2SetTimeTYPE> set_time{"fmi2SetTime"};
  Function<fmi2SetContinuousStatesTYPE> set_states{"fmi2SetContinuousStates"};
  Function<fmi2GetContinuousStatesTYPE> get_states{"fmi2GetContinuousStates"};
  Function<fmi2GetDerivativesTYPE> get_derivatives{"fmi2GetDerivatives"};
  Function<fmi2GetEventIndicatorsTYPE> get_event_indicators{"fmi2GetEventIndicators"};
  Function<fmi2CompletedIntegratorStepTYPE> completed_integrator_step_fn{"fmi2CompletedIntegratorStep"};
  Function<fmi2DoStepTYPE> do_step_fn{"fmi2DoStep"};
  fmi2CallbackFunctions callbacks{};  // the FMU keeps the pointer to them

  void bind(const Library& lib, Kind kind) {
    bind_all(lib, instantiate_fn, free_instance, setup_experiment, enter_initialization_mode_fn,
             exit_initialization_mode, terminate, get_real_fn, set_real_fn, set_integer_fn, set_boolean_fn);
    if (kind == Kind::model_exchange)
      bind_all(lib, enter_event_mode, update_discrete_states_fn, enter_continuous_time_mode, set_time, set_states,
               get_states, get_derivatives, get_event_indicators, completed_integrator_step_fn);
    else
      bind_all(lib, do_step_fn);
  }
  Handle instantiate(Kind kind, const std::string& name, const ModelDescription& md,
                     const std::filesystem::path& root, Environment& env) {
    callbacks = {&fmi2_logger, &fmi2_calloc, &fmi2_free, nullptr, &env};
    const std::string resources = file_uri(root / "resources");
    return instantiate_fn.f(name.c_str(), kind == Kind::model_exchange ? fmi2ModelExchange : fmi2CoSimulation,
                            md.token.c_str(), resources.c_str(), &callbacks, fmi2False, fmi2False);
  }

  Status set_real(Handle c, const std::vector<std::uint32_t>& vr, const double* v) const {
    return set_real_fn(c, vr.data(), vr.size(), v);
  }
  Status get_real(Handle c, const std::vector<std::uint32_t>& vr, double* v) const {
    return get_real_fn(c, vr.data(), vr.size(), v);
  }
  Status set_integer(Handle c, const std::vector<std::uint32_t>& vr, const int* v) const {
    return set_integer_fn(c, vr.data(), vr.size(), v);
  }
  Status set_boolean(Handle c, const std::vector<std::uint32_t>& vr, const bool* v) const {
    std::vector<fmi2Boolean> b(v, v + vr.size());
    return set_boolean_fn(c, vr.data(), vr.size(), b.data());
  }
  template <class Check>
  void enter_initialization_mode(Handle c, double start_time, Check&& check) const {
    check(setup_experiment(c, fmi2False, 0.0, start_time, fmi2False, 0.0));
    check(enter_initialization_mode_fn(c));
  }
  Status update_discrete_states(Handle c, DiscreteUpdate& u) const {
    // One event-info record across the rounds, as FMI 2.0 hands it back.
    fmi2EventInfo info{u.again, u.terminate, u.nominals_changed, u.values_changed, u.next_time_defined, u.next_time};
    const Status s = update_discrete_states_fn(c, &info);
    u = {info.newDiscreteStatesNeeded != fmi2False, info.terminateSimulation != fmi2False,
         info.nominalsOfContinuousStatesChanged != fmi2False, info.valuesOfContinuousStatesChanged != fmi2False,
         info.nextEventTimeDefined != fmi2False, info.nextEventTime};
    return s;
  }
  Status completed_integrator_step(Handle c, bool& enter_event, bool& terminate_now) const {
    fmi2Boolean enter = fmi2False, stop = fmi2False;
    const Status s = completed_integrator_step_fn(c, fmi2True, &enter, &stop);
    enter_event = enter != fmi2False;
    terminate_now = stop != fmi2False;
    return s;
  }
  Status do_step(Handle c, double t, double h, bool& terminate_now) const {
    terminate_now = false;  // FMI 2.0 tells it only through fmi2GetBooleanStatus
    return do_step_fn(c, t, h, fmi2True);
  }
};

/* ---- FMI 3.0 --------------------------------------------------------------- */

void fmi3_logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
  if (!env || !message) return;
  try {
    static_cast<Environment*>(env)->message(status, category, message);
  } catch (...) {
  }
}

/** The FMI 3.0 functions, each call in the shape Instance expects. */
struct Fmi3Calls {
  using Handle = fmi3Instance;
  static constexpr FmiVersion version = FmiVersion::v3;
  static constexpr const char* instantiate_name = "fmi3Instantiate";
  static constexpr const char* token_name = "instantiationToken";

  Function<fmi3FreeInstanceTYPE> free_instance{"fmi3FreeInstance"};
  Function<fmi3EnterInitializationModeTYPE> enter_initialization_mode_fn{"fmi3EnterInitializationMode"};
  Function<fmi3ExitInitializationModeTYPE> exit_initialization_mode{"fmi3ExitInitializationMode"};
  Function<fmi3TerminateTYPE> terminate{"fmi3Terminate"};
  Function<fmi3GetFloat64TYPE> get_real_fn{"fmi3GetFloat64"};
  Function<fmi3SetFloat64TYPE> set_real_fn{"fmi3SetFloat64"};
  Function<fmi3SetInt32TYPE> set_integer_fn{"fmi3SetInt32"};
  Function<fmi3SetBooleanTYPE> set_boolean_fn{"fmi3SetBoolean"};
  Function<fmi3InstantiateModelExchangeTYPE> instantiate_me{"fmi3InstantiateModelExchange"};
  Function<fmi3EnterEventModeTYPE> enter_event_mode{"fmi3EnterEventMode"};
  Function<fmi3UpdateDiscreteStatesTYPE> update_discrete_states_fn{"fmi3UpdateDiscreteStates"};
  Function<fmi3EnterContinuousTimeModeTYPE> enter_continuous_time_mode{"fmi3EnterContinuousTimeMode"};
  Function<fmi3SetTimeTYPE> set_time{"fmi3SetTime"};
  Function<fmi3SetContinuousStatesTYPE> set_states{"fmi3SetContinuousStates"};
  Function<fmi3GetContinuousStatesTYPE> get_states{"fmi3GetContinuousStates"};
  Function<fmi3GetContinuousStateDerivativesTYPE> get_derivatives{"fmi3GetContinuousStateDerivatives"};
  Function<fmi3GetEventIndicatorsTYPE> get_event_indicators{"fmi3GetEventIndicators"};
  Function<fmi3CompletedIntegratorStepTYPE> completed_integrator_step_fn{"fmi3CompletedIntegratorStep"};
  Function<fmi3InstantiateCoSimulationTYPE> instantiate_cs{"fmi3InstantiateCoSimulation"};
  Function<fmi3DoStepTYPE> do_step_fn{"fmi3DoStep"};

  void bind(const Library& lib, Kind kind) {
    bind_all(lib, free_instance, enter_initialization_mode_fn, exit_initialization_mode, terminate, get_real_fn,
             set_real_fn, set_integer_fn, set_boolean_fn);
    if (kind == Kind::model_exchange)
      bind_all(lib, instantiate_me, enter_event_mode, update_discrete_states_fn, enter_continuous_time_mode,
               set_time, set_states, get_states, get_derivatives, get_event_indicators, completed_integrator_step_fn);
    else
      bind_all(lib, instantiate_cs, do_step_fn);
  }
  Handle instantiate(Kind kind, const std::string& name, const ModelDescription& md,
                     const std::filesystem::path& root, Environment& env) const {
    const std::string resources = (root / "resources").string() + "/";
    if (kind == Kind::model_exchange)
      return instantiate_me.f(name.c_str(), md.token.c_str(), resources.c_str(), false, false, &env, &fmi3_logger);
    return instantiate_cs.f(name.c_str(), md.token.c_str(), resources.c_str(), false, false, false, false, nullptr,
                            0, &env, &fmi3_logger, nullptr);
  }

  Status set_real(Handle c, const std::vector<std::uint32_t>& vr, const double* v) const {
    return set_real_fn(c, vr.data(), vr.size(), v, vr.size());
  }
  Status get_real(Handle c, const std::vector<std::uint32_t>& vr, double* v) const {
    return get_real_fn(c, vr.data(), vr.size(), v, vr.size());
  }
  Status set_integer(Handle c, const std::vector<std::uint32_t>& vr, const int* v) const {
    std::vector<fmi3Int32> i(v, v + vr.size());
    return set_integer_fn(c, vr.data(), vr.size(), i.data(), vr.size());
  }
  Status set_boolean(Handle c, const std::vector<std::uint32_t>& vr, const bool* v) const {
    return set_boolean_fn(c, vr.data(), vr.size(), v, vr.size());
  }
  template <class Check>
  void enter_initialization_mode(Handle c, double start_time, Check&& check) const {
    check(enter_initialization_mode_fn(c, false, 0.0, start_time, false, 0.0));
  }
  Status update_discrete_states(Handle c, DiscreteUpdate& u) const {
    fmi3Boolean again = u.again, terminate_now = false, nominals = false, values = false, defined = false;
    fmi3Float64 next = 0.0;
    const Status s = update_discrete_states_fn(c, &again, &terminate_now, &nominals, &values, &defined, &next);
    u = {again, terminate_now, nominals, values, defined, next};
    return s;
  }
  Status completed_integrator_step(Handle c, bool& enter_event, bool& terminate_now) const {
    return completed_integrator_step_fn(c, true, &enter_event, &terminate_now);
  }
  Status do_step(Handle c, double t, double h, bool& terminate_now) const {
    fmi3Boolean event = false, early = false;
    fmi3Float64 reached = t;
    terminate_now = false;
    return do_step_fn(c, t, h, true, &event, &terminate_now, &early, &reached);
  }
};

/* ---- One instance, either version ------------------------------------------ */

/** The FMI call sequences (instantiation, initialisation, event iteration,
 *  steps) written once over the calls of one FMI version. */
template <class Calls>
class Instance final : public FmuInstance {
 public:
  Instance(const ModelDescription& md, Kind kind, const std::filesystem::path& root, const std::string& name,
           LogSink log)
      : md_(md), kind_(kind) {
    env_.sink = std::move(log);
    env_.model = md.model_name;
    const auto& id = kind == Kind::model_exchange ? md.model_exchange.model_identifier
                                                  : md.co_simulation.model_identifier;
    lib_ = std::make_unique<Library>(root / "binaries" / platform_folder(Calls::version) / (id + ".so"));
    calls_.bind(*lib_, kind);
    c_ = calls_.instantiate(kind, name, md, root, env_);
    if (!c_)
      throw FmiCallError("FMU '" + md.model_name + "': " + Calls::instantiate_name +
                         " returned NULL (the binary refused the " + Calls::token_name + " " + md.token +
                         " of modelDescription.xml, or could not start)" +
                         (env_.last_message.empty() ? "" : ": " + env_.last_message));
  }
  ~Instance() override {
    if (!c_) return;
    if (initialised_ && !failed_) calls_.terminate.f(c_);
    if (!fatal_) calls_.free_instance.f(c_);
  }
  Instance(const Instance&) = delete;
  Instance& operator=(const Instance&) = delete;

  void set_real(const std::vector<std::uint32_t>& vr, const double* v) override {
    if (!vr.empty()) check(calls_.set_real(c_, vr, v));
  }
  void get_real(const std::vector<std::uint32_t>& vr, double* v) override {
    if (!vr.empty()) check(calls_.get_real(c_, vr, v));
  }
  void set_integer(const std::vector<std::uint32_t>& vr, const int* v) override {
    if (!vr.empty()) check(calls_.set_integer(c_, vr, v));
  }
  void set_boolean(const std::vector<std::uint32_t>& vr, const bool* v) override {
    if (!vr.empty()) check(calls_.set_boolean(c_, vr, v));
  }
  void initialize(double start_time) override {
    now_ = start_time;
    calls_.enter_initialization_mode(c_, start_time, [this](Status s) { check(s); });
    check(calls_.exit_initialization_mode(c_));
    initialised_ = true;
    if (kind_ == Kind::model_exchange) iterate();  // leaving initialisation mode enters event mode
  }
  void set_time(double t) override {
    now_ = t;
    check(calls_.set_time(c_, t));
  }
  void set_states(const double* x, std::size_t n) override {
    if (n) check(calls_.set_states(c_, x, n));
  }
  void get_states(double* x, std::size_t n) override {
    if (n) check(calls_.get_states(c_, x, n));
  }
  void get_derivatives(double* dx, std::size_t n) override {
    if (n) check(calls_.get_derivatives(c_, dx, n));
  }
  void get_event_indicators(double* z, std::size_t n) override {
    if (n) check(calls_.get_event_indicators(c_, z, n));
  }
  EventResult handle_event() override {
    check(calls_.enter_event_mode(c_));
    return iterate();
  }
  StepReply completed_integrator_step() override {
    bool enter = false, terminate = false;
    const Status s = calls_.completed_integrator_step(c_, enter, terminate);
    check(s);
    if (terminate) terminated(s.function);
    return {enter};
  }
  void do_step(double t, double h) override {
    now_ = t;
    bool terminate = false;
    const Status s = calls_.do_step(c_, t, h, terminate);
    check(s);
    if (terminate)
      throw FmiCallError("FMU '" + md_.model_name + "': " + s.function + " at t = " + std::to_string(t) +
                         " s asked to terminate the simulation" +
                         (env_.last_message.empty() ? "" : ": " + env_.last_message));
    now_ = t + h;
  }

 private:
  /** Fail unless the call returned OK or Warning. */
  void check(Status status) {
    if (status.code == 0 || status.code == 1) return;
    std::ostringstream os;
    os.precision(17);
    os << "FMU '" << md_.model_name << "': " << status.function << " at t = " << now_ << " s returned "
       << status_name(status.code);
    if (!env_.last_message.empty()) os << ": " << env_.last_message;
    if (status.code >= 3) failed_ = true;  // Error: only freeing is allowed
    if (status.code == 4) fatal_ = true;   // Fatal: not even that
    throw FmiCallError(os.str());
  }
  /** The FMU asked, from @p function, for the end of the simulation. */
  [[noreturn]] void terminated(const char* function) const {
    std::ostringstream os;
    os.precision(15);  // the time as the run's own messages print it (3.3, not 3.2999999999999998)
    os << "FMU '" << md_.model_name << "': " << function << " at t = " << now_
       << " s asked to terminate the simulation";
    if (!env_.last_message.empty()) os << ": " << env_.last_message;
    throw FmiCallError(os.str());
  }
  /** Update the discrete states until the FMU needs no further round, then
   *  return to continuous-time mode. */
  EventResult iterate() {
    EventResult r;
    DiscreteUpdate u;
    for (int round = 1; u.again; ++round) {
      const Status s = calls_.update_discrete_states(c_, u);
      check(s);
      r.states_changed = r.states_changed || u.values_changed;
      if (u.terminate) {
        r.terminate = true;
        return r;
      }
      if (u.again && round == 1000)
        throw FmiCallError("FMU '" + md_.model_name + "': " + s.function + " at t = " + std::to_string(now_) +
                           " s still asks for another round after 1000");
    }
    r.has_next_time = u.next_time_defined;
    r.next_time = u.next_time;
    check(calls_.enter_continuous_time_mode(c_));
    return r;
  }

  const ModelDescription& md_;
  Kind kind_;
  Environment env_;
  std::unique_ptr<Library> lib_;
  Calls calls_;
  typename Calls::Handle c_{nullptr};
  bool initialised_{false};
  bool failed_{false};
  bool fatal_{false};
};

}  // namespace

std::string platform_folder(FmiVersion version) {
#if defined(__x86_64__)
  return version == FmiVersion::v2 ? "linux64" : "x86_64-linux";
#elif defined(__aarch64__)
  return version == FmiVersion::v2 ? "aarch64-linux" : "aarch64-linux";
#else
  return version == FmiVersion::v2 ? "linux32" : "x86-linux";
#endif
}

std::unique_ptr<FmuInstance> instantiate(const ModelDescription& md, Kind kind, const std::filesystem::path& root,
                                         const std::string& instance_name, LogSink log) {
  if (md.version == FmiVersion::v2)
    return std::make_unique<Instance<Fmi2Calls>>(md, kind, root, instance_name, std::move(log));
  return std::make_unique<Instance<Fmi3Calls>>(md, kind, root, instance_name, std::move(log));
}

}  // namespace arcmas::plugins::fmu

// Host-side handles on plugin instances. Each wraps one create()d instance,
// translates its C calls into C++ (a failed call throws RunError with the
// plugin's last_error), and maps parameter errors reported by the plugin
// back to the YAML that set them. Each keeps its own copy of the plugin's
// vtable in the host's layout, so that a function the plugin's (older,
// shorter) layout does not reach reads as NULL; optional functions are
// checked before every call.
#pragma once

#include <algorithm>
#include <cstring>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/abi.h"
#include "arcmas/time.hpp"
#include "config/document.hpp"
#include "plugin/plugin_loader.hpp"

namespace arcmas {

/** Answers a plugin's request to call an LLM backend by name. */
using LlmCallFn = std::function<int32_t(const std::string& backend, std::string_view request,
                                        arcmas_llm_reply2* reply)>;

class PluginInstance {
 public:
  /** Create an instance of @p plugin from the params at @p params_pointer in
   *  @p doc (validated against the plugin's schema first). ConfigError,
   *  located in the YAML, if the plugin rejects them. */
  PluginInstance(const LoadedPlugin& plugin, const Document& doc, const std::string& params_pointer,
                 const nlohmann::json& context, LlmCallFn llm = {});
  virtual ~PluginInstance();
  PluginInstance(const PluginInstance&) = delete;
  PluginInstance& operator=(const PluginInstance&) = delete;

  /** The LLM backends its params name (pointer of the key, backend name):
   *  the keys its schema marks with "x-arcmas-llm-backend": true, defaults
   *  included, so the assembler can check them before the first call. */
  const std::vector<std::pair<std::string, std::string>>& backend_references() const { return backend_refs_; }
  /** The files its params name (pointer of the key, the file as the host
   *  resolved it): the keys its schema marks with "x-arcmas-path": true. A
   *  run records them (with their hashes) so that a replay or a resume runs
   *  the same files. */
  const std::vector<std::pair<std::string, std::filesystem::path>>& file_parameters() const { return file_params_; }
  const std::string& plugin_name() const { return name_; }
  const std::string& plugin_version() const { return version_; }
  const std::filesystem::path& path() const { return path_; }

 protected:
  /** The plugin's vtable as a @p VTable of the host's layout: the first
   *  min(vtable_size, sizeof(VTable)) bytes of it, whole function pointers
   *  only, and NULL for every function past them. */
  template <class VTable>
  VTable copied_vtable() const {
    static_assert(std::is_trivially_copyable_v<VTable>);
    VTable vt{};
    constexpr std::size_t kFn = sizeof(void (*)());
    static_assert(sizeof(VTable) % kFn == 0, "a vtable holds function pointers only");
    const std::size_t n = std::min<std::size_t>(descriptor_->vtable_size, sizeof vt) / kFn * kFn;
    std::memcpy(&vt, descriptor_->vtable, n);
    return vt;
  }
  /** The plugin's last_error text (may be null). */
  const char* last_error() const;
  /** Throw RunError if @p status is not OK, naming @p call and the plugin's
   *  error; located at the parameter when the plugin reported one during
   *  the call (a limit its params set was passed, say). */
  void check(int32_t status, const char* call) const;
  arcmas_instance handle_{nullptr};

 private:
  static void host_log(void* ctx, int32_t level, const char* message) noexcept;
  static void host_param_error(void* ctx, const char* key, const char* message) noexcept;
  static int32_t host_call_llm(void* ctx, const char* backend, const char* request,
                               arcmas_llm_reply* reply) noexcept;
  static int32_t host_call_llm2(void* ctx, const char* backend, const char* request,
                                arcmas_llm_reply2* reply) noexcept;

  const arcmas_plugin_descriptor* descriptor_;
  std::vector<std::pair<std::string, std::string>> backend_refs_;
  std::vector<std::pair<std::string, std::filesystem::path>> file_params_;
  std::string name_, version_;
  std::filesystem::path path_;
  arcmas_host host_{};
  LlmCallFn llm_;
  std::vector<std::pair<std::string, std::string>> param_errors_;
  std::string params_pointer_;
  SourceMap params_map_;  // where the input was written, for errors reported while running
  std::vector<std::string> create_log_;
  std::mutex log_mutex_;  // agents polled in parallel may log at once
};

/** What a plant's describe() says of the plant ABI's optional growth, checked
 *  against the functions its vtable has (PlantInstance::read_growth). */
struct PlantGrowth {
  std::size_t outputs{0};           // entries of "outputs"
  std::size_t event_indicators{0};  // "event_indicators": n
  bool event_update{false};         // the vtable has event_update
  bool self_stepping{false};        // "stepping": "self"
  bool completed_steps{false};      // "completed_steps": true: told of every accepted solver step
  /** Whether the host's integration of this plant differs from a plain set
   *  of ODEs (events to look for or handle). */
  bool has_events() const { return event_indicators > 0 || event_update || completed_steps; }
};

class PlantInstance final : public PluginInstance {
 public:
  PlantInstance(const LoadedPlugin& plugin, const Document& doc, const std::string& params_pointer,
                const nlohmann::json& context);
  nlohmann::json describe() const;
  /** The growth @p described (this plant's describe()) declares. Throws
   *  std::runtime_error naming the plant when describe() and the vtable
   *  disagree (outputs or event indicators declared without their function,
   *  "stepping": "self" without do_step, a function given but not declared)
   *  or a value has the wrong type; the caller locates it. */
  PlantGrowth read_growth(const nlohmann::json& described) const;
  void derivatives(double t, const double* x, const double* u, const double* d, double* dx) const {
    check(vt_.derivatives(handle_, t, x, u, d, dx), "derivatives");
  }
  /** Whether the plant has an analytic Jacobian: its vtable has the pointer
   *  (and, for plugins built before the pointer was the one signal, their
   *  describe() does not say "jacobian": false). */
  bool has_jacobian() const { return vt_.jacobian != nullptr && !legacy_no_jacobian_; }
  /** RunError if the plant has none (see has_jacobian()). */
  void jacobian(double t, const double* x, const double* u, const double* d, double* jac) const;

  // The optional growth (abi.h); each is RunError if the plant lacks it.
  void outputs(double t, const double* x, const double* u, const double* d, double* y) const;
  void event_indicators(double t, const double* x, const double* u, const double* d, double* z) const;
  arcmas_plant_event event_update(double t, double* x, const double* u, const double* d) const;
  /** RunError naming the plant, do_step, the step's time span and the
   *  plugin's last error when the step fails. */
  void do_step(double t, double h, double* x, const double* u, const double* d) const;
  /** RunError naming the plant, the time and the plugin's last error when
   *  the call fails. */
  arcmas_plant_step completed_step(double t, const double* x, const double* u, const double* d) const;
  /** The plugin's last error, or "no reason given". */
  std::string error_text() const {
    const char* why = last_error();
    return why && *why ? why : "no reason given";
  }

 private:
  void require(const void* fn, const char* call) const;
  arcmas_plant_vtable vt_ = copied_vtable<arcmas_plant_vtable>();
  bool legacy_no_jacobian_{false};
};

class OperatorInstance final : public PluginInstance {
 public:
  using PluginInstance::PluginInstance;
  nlohmann::json describe() const;
  arcmas_proposal propose(const arcmas_observation& obs) const {
    arcmas_proposal p{0.0, -1, nullptr};
    check(vt_.propose(handle_, &obs, &p), "propose");
    return p;
  }
  void applied(SimTime t, double u) const { check(vt_.applied(handle_, t, u), "applied"); }
  /** The plugin's extra log fields as JSON object text ("{}" if none). */
  std::string_view record() const;
  /** The plugin's run totals {name: number} (empty if it keeps none). */
  nlohmann::json counters() const;

 private:
  arcmas_operator_vtable vt_ = copied_vtable<arcmas_operator_vtable>();
};

/** An orchestrator or a controller: both set the MVs. */
class ArbiterInstance final : public PluginInstance {
 public:
  ArbiterInstance(const LoadedPlugin& plugin, const Document& doc, const std::string& params_pointer,
                  const nlohmann::json& context, LlmCallFn llm = {});
  nlohmann::json describe() const;
  void arbitrate(const arcmas_arbitration_input& in, arcmas_arbitration_output& out) const;
  /** Per MV, the conditioning stage of the last arbitration that changed the
   *  value (index into the elements), -1 for none; all -1 when the plugin
   *  has no `conditioned` function. */
  void conditioned(int32_t* stage, std::size_t n_mv) const;
  /** As OperatorInstance::record(). */
  std::string_view record() const;
  bool is_controller() const { return controller_; }
  /** A controller's run totals {name: number} (empty if it keeps none; an
   *  orchestrator keeps none). */
  nlohmann::json counters() const;
  /** Whether the controller writes controller.jsonl (it has log_step). */
  bool logs_steps() const { return controller_ && controller_vt_.log_step; }
  /** Whether its last step gets a line in controller.jsonl. */
  bool log_step() const { return logs_steps() && controller_vt_.log_step(handle_) != 0; }
  /** Whether the orchestrator declares tunables (both optional functions
   *  present); a controller never does. */
  bool has_tunables() const { return !controller_ && orchestrator_vt_.tunables && orchestrator_vt_.set_tunables; }
  /** Its tunables {"tunables":[{"name","unit","min","max","value","description"}]};
   *  RunError if it has none or the text is not that. */
  nlohmann::json tunables() const;
  /** Apply @p update ({name: number}); empty on success, else the
   *  orchestrator's reason (every parameter then stays as it was). */
  std::string set_tunables(const std::string& update) const;

 private:
  bool controller_;
  // Only the one of the plugin's kind is filled; the other stays all NULL.
  arcmas_orchestrator_vtable orchestrator_vt_{};
  arcmas_controller_vtable controller_vt_{};
};

/** A supervisor: one answer per tick (JSON text, see abi.h). */
class SupervisorInstance final : public PluginInstance {
 public:
  using PluginInstance::PluginInstance;
  /** The answer to @p snapshot at @p t; RunError if the call fails. */
  std::string tick(SimTime t, const std::string& snapshot) const;
  /** As OperatorInstance::record(). */
  std::string_view record() const;
  /** As OperatorInstance::counters(). */
  nlohmann::json counters() const;

 private:
  arcmas_supervisor_vtable vt_ = copied_vtable<arcmas_supervisor_vtable>();
};

/** The same for an LLM backend. */
class LlmInstance final : public PluginInstance {
 public:
  using PluginInstance::PluginInstance;
  /** Never throws: a failed call comes back as a reply with an error and
   *  its reason as a code, the plugin's own (complete2) or, from a plugin
   *  built before the codes, the reason its error text names. */
  arcmas_llm_reply2 complete(const std::string& request) const;
  /** Whether the plugin answers with codes (has complete2). */
  bool gives_reason_codes() const { return vt_.complete2 != nullptr; }

 private:
  arcmas_llm_vtable vt_ = copied_vtable<arcmas_llm_vtable>();
};

}  // namespace arcmas

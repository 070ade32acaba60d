// Host-side handles on plugin instances. Each wraps one create()d instance,
// translates its C calls into C++ (a failed call throws RunError with the
// plugin's last_error), and maps parameter errors reported by the plugin
// back to the YAML that set them.
#pragma once

#include <functional>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/abi.h"
#include "arcmas/time.hpp"
#include "config/document.hpp"
#include "plugin/plugin_loader.hpp"

namespace arcmas {

/** Answers a plugin's request to call an LLM backend by name. */
using LlmCallFn = std::function<int32_t(const std::string& backend, const std::string& request,
                                        arcmas_llm_reply* reply)>;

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

  const std::string& plugin_name() const { return name_; }
  const std::string& plugin_version() const { return version_; }
  const std::filesystem::path& path() const { return path_; }

 protected:
  template <class VTable>
  const VTable& vtable() const {
    return *static_cast<const VTable*>(descriptor_->vtable);
  }
  /** Throw RunError if @p status is not OK, naming @p call and the plugin's error. */
  void check(int32_t status, const char* call) const;
  arcmas_instance handle_{nullptr};

 private:
  static void host_log(void* ctx, int32_t level, const char* message) noexcept;
  static void host_param_error(void* ctx, const char* key, const char* message) noexcept;
  static int32_t host_call_llm(void* ctx, const char* backend, const char* request,
                               arcmas_llm_reply* reply) noexcept;

  const arcmas_plugin_descriptor* descriptor_;
  std::string name_, version_;
  std::filesystem::path path_;
  arcmas_host host_{};
  LlmCallFn llm_;
  std::vector<std::pair<std::string, std::string>> param_errors_;
  std::vector<std::string> create_log_;
  std::mutex log_mutex_;  // agents polled in parallel may log at once
};

class PlantInstance final : public PluginInstance {
 public:
  using PluginInstance::PluginInstance;
  nlohmann::json describe() const;
  void derivatives(double t, const double* x, const double* u, const double* d, double* dx) const {
    check(vtable<arcmas_plant_vtable>().derivatives(handle_, t, x, u, d, dx), "derivatives");
  }
  void jacobian(double t, const double* x, const double* u, const double* d, double* jac) const {
    check(vtable<arcmas_plant_vtable>().jacobian(handle_, t, x, u, d, jac), "jacobian");
  }
};

class OperatorInstance final : public PluginInstance {
 public:
  using PluginInstance::PluginInstance;
  nlohmann::json describe() const;
  arcmas_proposal propose(const arcmas_observation& obs) const {
    arcmas_proposal p{0.0, -1, nullptr};
    check(vtable<arcmas_operator_vtable>().propose(handle_, &obs, &p), "propose");
    return p;
  }
  void applied(SimTime t, double u) const {
    check(vtable<arcmas_operator_vtable>().applied(handle_, t, u), "applied");
  }
  /** The plugin's extra log fields as JSON object text ("{}" if none). */
  std::string_view record() const;
  /** The plugin's run totals {name: number} (empty if it keeps none). */
  nlohmann::json counters() const;
};

/** An orchestrator or a controller: both set the MVs. */
class ArbiterInstance final : public PluginInstance {
 public:
  ArbiterInstance(const LoadedPlugin& plugin, const Document& doc, const std::string& params_pointer,
                  const nlohmann::json& context, LlmCallFn llm = {});
  nlohmann::json describe() const;
  void arbitrate(const arcmas_arbitration_input& in, arcmas_arbitration_output& out) const;
  /** As OperatorInstance::record(). */
  std::string_view record() const;
  bool is_controller() const { return controller_; }

 private:
  bool controller_;
};

/** The same for an LLM backend. */
class LlmInstance final : public PluginInstance {
 public:
  using PluginInstance::PluginInstance;
  /** Never throws: a failed call comes back as a reply with an error. */
  arcmas_llm_reply complete(const std::string& request) const;
};

}  // namespace arcmas

#include "plugin/plugin_instance.hpp"

#include <fmt/format.h>
#include <spdlog/logger.h>

#include "arcmas/llm_reason.hpp"
#include "arcmas/schema_defaults.hpp"
#include "base/errors.hpp"
#include "config/document.hpp"
#include "plugin/context_check.hpp"
#include "output/log.hpp"

namespace arcmas {

namespace {

// "stages.2.agents" -> "/stages/2/agents"
std::string dotted_to_pointer(const std::string& key) {
  std::string out;
  std::string part;
  auto flush = [&] {
    out += '/' + escape_pointer_segment(part);
    part.clear();
  };
  for (char c : key) {
    if (c == '.')
      flush();
    else
      part += c;
  }
  if (!part.empty() || !key.empty()) flush();
  return out;
}

nlohmann::json parse_described(const char* text, const std::string& plugin) {
  try {
    return nlohmann::json::parse(text ? text : "{}");
  } catch (const std::exception& e) {
    throw RunError(fmt::format("plugin '{}': describe() is not valid JSON: {}", plugin, e.what()));
  }
}

// A plugin's record text goes into the log as it is; it must at least look
// like one JSON object.
std::string_view checked_object(const char* text, const std::string& plugin) {
  if (!text) return "{}";
  std::string_view v(text);
  while (!v.empty() && (v.front() == ' ' || v.front() == '\n')) v.remove_prefix(1);
  while (!v.empty() && (v.back() == ' ' || v.back() == '\n')) v.remove_suffix(1);
  if (v.size() < 2 || v.front() != '{' || v.back() != '}' || v.find('\n') != std::string_view::npos)
    throw RunError(fmt::format("plugin '{}': record() must return one JSON object on one line", plugin));
  return v;
}

}  // namespace

PluginInstance::PluginInstance(const LoadedPlugin& plugin, const Document& doc,
                               const std::string& params_pointer, const nlohmann::json& context,
                               LlmCallFn llm)
    : descriptor_(plugin.descriptor),
      name_(plugin.descriptor->name ? plugin.descriptor->name : ""),
      version_(plugin.descriptor->version ? plugin.descriptor->version : ""),
      path_(plugin.path),
      llm_(std::move(llm)),
      params_pointer_(params_pointer),
      params_map_(doc.map) {
  if (context_checks_enabled())
    check_host_context(static_cast<arcmas_kind>(descriptor_->kind), context, name_);
  const nlohmann::json::json_pointer ptr(params_pointer);
  nlohmann::json params = doc.json.contains(ptr) ? doc.json.at(ptr) : nlohmann::json::object();
  if (descriptor_->param_schema) {
    nlohmann::json schema;
    try {
      schema = nlohmann::json::parse(descriptor_->param_schema);
    } catch (const std::exception& e) {
      throw ConfigError(fmt::format("{}: the plugin's parameter schema does not parse: {}",
                                    path_.string(), e.what()));
    }
    // The assembler makes sure every instance has a params object.
    validate_against(doc, schema, params_pointer);
    // A plugin finds its schema's defaults in its params and need not
    // repeat them in code.
    sdk::fill_defaults(params, schema);
    if (auto props = schema.find("properties"); props != schema.end() && props->is_object())
      for (const auto& [key, sub] : props->items())
        if (sub.is_object() && sub.value("x-arcmas-llm-backend", false) && params.contains(key) &&
            params.at(key).is_string())
          backend_refs_.emplace_back(child_pointer(params_pointer, key), params.at(key).get<std::string>());
    // A parameter the schema marks "x-arcmas-path" names a file relative to
    // the YAML file that gives it (or the current folder, for a --set); the
    // plugin gets the resolved path, since it knows no YAML file.
    if (auto props = schema.find("properties"); props != schema.end() && props->is_object())
      for (const auto& [key, sub] : props->items())
        if (sub.is_object() && sub.value("x-arcmas-path", false) && params.contains(key) &&
            params.at(key).is_string())
        {
          const std::string pointer = child_pointer(params_pointer, key);
          const std::filesystem::path file = resolve_relative(doc, pointer, params.at(key).get<std::string>());
          params[key] = file.string();
          file_params_.emplace_back(pointer, std::filesystem::absolute(file).lexically_normal());
        }
  }
  host_.struct_size = sizeof(arcmas_host);
  host_.ctx = this;
  host_.log = &host_log;
  host_.param_error = &host_param_error;
  host_.call_llm = &host_call_llm;
  host_.call_llm2 = &host_call_llm2;
  const std::string params_text = params.dump();
  const std::string context_text = context.dump();
  handle_ = descriptor_->create(&host_, params_text.c_str(), context_text.c_str());
  if (!param_errors_.empty()) {
    if (handle_) descriptor_->destroy(handle_);
    handle_ = nullptr;
    const auto& [key, message] = param_errors_.front();
    throw ConfigError(locate(doc.map, params_pointer + dotted_to_pointer(key), message));
  }
  if (!handle_) {
    std::string why = create_log_.empty() ? "no reason given" : create_log_.back();
    throw ConfigError(locate(doc.map, params_pointer,
                             fmt::format("plugin '{}' could not be created: {}", name_, why)));
  }
}

PluginInstance::~PluginInstance() {
  if (handle_) descriptor_->destroy(handle_);
}

const char* PluginInstance::last_error() const {
  return descriptor_->last_error ? descriptor_->last_error(handle_) : nullptr;
}

void PluginInstance::check(int32_t status, const char* call) const {
  if (status == ARCMAS_OK) return;
  if (!param_errors_.empty()) {
    const auto& [key, message] = param_errors_.back();
    throw RunError(locate(params_map_, params_pointer_ + dotted_to_pointer(key), message));
  }
  const char* why = descriptor_->last_error ? descriptor_->last_error(handle_) : nullptr;
  throw RunError(fmt::format("plugin '{}' {}() failed: {}", name_, call, why ? why : "no reason given"));
}

// The host callbacks run inside plugin (C) frames: nothing may escape them.
void PluginInstance::host_log(void* ctx, int32_t level, const char* message) noexcept {
  try {
    auto* self = static_cast<PluginInstance*>(ctx);
    const std::string text = message ? message : "";
    if (level >= ARCMAS_LOG_ERROR) {
      std::lock_guard<std::mutex> lock(self->log_mutex_);
      self->create_log_.push_back(text);
    }
    // A plugin's information lines (a guard override, say) can come at every
    // poll: they are shown with -v, its warnings and errors always.
    const auto severity = level >= ARCMAS_LOG_ERROR  ? spdlog::level::err
                          : level == ARCMAS_LOG_WARN ? spdlog::level::warn
                                                     : spdlog::level::debug;
    host_logger().log(severity, "{}: {}", self->name_, text);
  } catch (...) {
  }
}

void PluginInstance::host_param_error(void* ctx, const char* key, const char* message) noexcept {
  try {
    auto* self = static_cast<PluginInstance*>(ctx);
    self->param_errors_.emplace_back(key ? key : "", message ? message : "bad parameter");
  } catch (...) {
  }
}

int32_t PluginInstance::host_call_llm2(void* ctx, const char* backend, const char* request,
                                       arcmas_llm_reply2* reply) noexcept {
  auto* self = static_cast<PluginInstance*>(ctx);
  if (!reply || reply->struct_size < ARCMAS_LLM_REPLY2_FIRST_SIZE) return ARCMAS_ERROR;
  reply->latency_s = 0;
  reply->attempts = 0;
  reply->request_hash = nullptr;
  try {
    if (!self->llm_) {
      reply->status = ARCMAS_ERROR;
      reply->reason = ARCMAS_LLM_REASON_TRANSPORT;
      reply->text = "";
      reply->error = "no LLM backends are configured";
      return ARCMAS_ERROR;
    }
    return self->llm_(backend ? backend : "", request ? std::string_view(request) : std::string_view(), reply);
  } catch (...) {
    reply->status = ARCMAS_ERROR;
    reply->reason = ARCMAS_LLM_REASON_TRANSPORT;
    reply->text = "";
    reply->error = "the host failed to call the backend";
    return ARCMAS_ERROR;
  }
}

// The first layout's call, still served: a caller built before the codes
// reads the reason from the error text, so the text is made to name it.
int32_t PluginInstance::host_call_llm(void* ctx, const char* backend, const char* request,
                                      arcmas_llm_reply* reply) noexcept {
  thread_local std::string error;  // valid until the calling thread's next call
  arcmas_llm_reply2 r{};
  r.struct_size = sizeof r;
  const int32_t status = host_call_llm2(ctx, backend, request, &r);
  reply->status = status;
  reply->text = r.text ? r.text : "";
  reply->error = r.error ? r.error : "";
  reply->latency_s = r.latency_s;
  reply->attempts = r.attempts;
  reply->request_hash = r.request_hash;
  if (status == ARCMAS_ERROR) {
    try {
      error = sdk::llm::error_text_for(sdk::llm::reason_of(r), reply->error);
      reply->error = error.c_str();
    } catch (...) {
    }
  }
  return status;
}

PlantInstance::PlantInstance(const LoadedPlugin& plugin, const Document& doc, const std::string& params_pointer,
                             const nlohmann::json& context)
    : PluginInstance(plugin, doc, params_pointer, context) {
  // The first SDK always set the pointer and said in describe() whether it
  // worked; a plugin built with it keeps its finite differences.
  legacy_no_jacobian_ = describe().value("jacobian", true) == false;
}

nlohmann::json PlantInstance::describe() const {
  return parse_described(vt_.describe(handle_), plugin_name());
}

void PlantInstance::jacobian(double t, const double* x, const double* u, const double* d,
                             double* jac) const {
  if (!vt_.jacobian)
    throw RunError(fmt::format("plugin '{}' has no analytic Jacobian", plugin_name()));
  check(vt_.jacobian(handle_, t, x, u, d, jac), "jacobian");
}

void PlantInstance::require(const void* fn, const char* call) const {
  if (!fn) throw RunError(fmt::format("plugin '{}' has no {}()", plugin_name(), call));
}

void PlantInstance::outputs(double t, const double* x, const double* u, const double* d, double* y) const {
  require(reinterpret_cast<const void*>(vt_.outputs), "outputs");
  check(vt_.outputs(handle_, t, x, u, d, y), "outputs");
}

void PlantInstance::event_indicators(double t, const double* x, const double* u, const double* d,
                                     double* z) const {
  require(reinterpret_cast<const void*>(vt_.event_indicators), "event_indicators");
  check(vt_.event_indicators(handle_, t, x, u, d, z), "event_indicators");
}

arcmas_plant_event PlantInstance::event_update(double t, double* x, const double* u, const double* d) const {
  require(reinterpret_cast<const void*>(vt_.event_update), "event_update");
  arcmas_plant_event e{0, 0, 0.0, 0};
  const int32_t status = vt_.event_update(handle_, t, x, u, d, &e);
  if (status != ARCMAS_OK) {
    const char* why = last_error();
    throw RunError(fmt::format("plugin '{}' event_update() failed at t = {} s: {}", plugin_name(), t,
                               why && *why ? why : "no reason given"));
  }
  return e;
}

arcmas_plant_step PlantInstance::completed_step(double t, const double* x, const double* u, const double* d) const {
  require(reinterpret_cast<const void*>(vt_.completed_step), "completed_step");
  arcmas_plant_step s{0, 0};
  const int32_t status = vt_.completed_step(handle_, t, x, u, d, &s);
  if (status != ARCMAS_OK) {
    const char* why = last_error();
    throw RunError(fmt::format("plugin '{}' completed_step() failed at t = {} s: {}", plugin_name(), t,
                               why && *why ? why : "no reason given"));
  }
  return s;
}

void PlantInstance::do_step(double t, double h, double* x, const double* u, const double* d) const {
  require(reinterpret_cast<const void*>(vt_.do_step), "do_step");
  const int32_t status = vt_.do_step(handle_, t, h, x, u, d);
  if (status == ARCMAS_OK) return;
  const char* why = last_error();
  throw RunError(fmt::format("plant '{}' do_step() from t = {} s over {} s failed: {}", plugin_name(), t, h,
                             why && *why ? why : "no reason given"));
}

PlantGrowth PlantInstance::read_growth(const nlohmann::json& described) const {
  PlantGrowth g;
  const std::string& p = plugin_name();
  if (const auto it = described.find("outputs"); it != described.end()) {
    if (!it->is_array())
      throw std::runtime_error(fmt::format("plant '{}': describe() \"outputs\" must be a list, got {}", p, it->dump()));
    g.outputs = it->size();
  }
  if (g.outputs > 0 && !vt_.outputs)
    throw std::runtime_error(
        fmt::format("plant '{}': describe() lists {} outputs but the plugin has no outputs() function", p, g.outputs));
  if (const auto it = described.find("event_indicators"); it != described.end()) {
    if (!it->is_number_integer() || it->get<long long>() < 0)
      throw std::runtime_error(fmt::format(
          "plant '{}': describe() \"event_indicators\" must be a whole number >= 0, got {}", p, it->dump()));
    g.event_indicators = it->get<std::size_t>();
  }
  if (g.event_indicators > 0 && !vt_.event_indicators)
    throw std::runtime_error(fmt::format(
        "plant '{}': describe() declares {} event indicators but the plugin has no event_indicators() function", p,
        g.event_indicators));
  if (g.event_indicators > 0 && !vt_.event_update)
    throw std::runtime_error(fmt::format(
        "plant '{}': describe() declares event indicators but the plugin has no event_update() to handle them", p));
  g.event_update = vt_.event_update != nullptr;
  if (const auto it = described.find("stepping"); it != described.end()) {
    if (!it->is_string() || (*it != "self" && *it != "host"))
      throw std::runtime_error(fmt::format(
          "plant '{}': describe() \"stepping\" must be \"self\" or \"host\", got {}", p, it->dump()));
    g.self_stepping = *it == "self";
  }
  if (g.self_stepping && !vt_.do_step)
    throw std::runtime_error(
        fmt::format("plant '{}': describe() says \"stepping\": \"self\" but the plugin has no do_step() function", p));
  if (g.self_stepping && g.event_indicators > 0)
    throw std::runtime_error(fmt::format(
        "plant '{}' steps itself and so handles its own events inside do_step(); it declares no event indicators", p));
  if (const auto it = described.find("completed_steps"); it != described.end()) {
    if (!it->is_boolean())
      throw std::runtime_error(
          fmt::format("plant '{}': describe() \"completed_steps\" must be true or false, got {}", p, it->dump()));
    g.completed_steps = it->get<bool>();
  }
  if (g.completed_steps && !vt_.completed_step)
    throw std::runtime_error(fmt::format(
        "plant '{}': describe() says \"completed_steps\": true but the plugin has no completed_step() function", p));
  if (g.completed_steps && !vt_.event_update)
    throw std::runtime_error(fmt::format(
        "plant '{}': describe() says \"completed_steps\": true but the plugin has no event_update() to handle the "
        "events it may ask for there",
        p));
  if (g.completed_steps && g.self_stepping)
    throw std::runtime_error(fmt::format(
        "plant '{}' steps itself: the host's solver takes no steps to tell it of (\"completed_steps\")", p));
  // A function describe() does not call for is left unused: a plugin that
  // wraps many models (the fmu plant) carries every function, and each
  // instance's describe() says which its model needs.
  return g;
}

nlohmann::json OperatorInstance::describe() const {
  return parse_described(vt_.describe(handle_), plugin_name());
}

std::string_view OperatorInstance::record() const {
  return checked_object(vt_.record ? vt_.record(handle_) : nullptr, plugin_name());
}

nlohmann::json OperatorInstance::counters() const {
  if (!vt_.counters) return nlohmann::json::object();
  return parse_described(vt_.counters(handle_), plugin_name());
}

ArbiterInstance::ArbiterInstance(const LoadedPlugin& plugin, const Document& doc,
                                 const std::string& params_pointer, const nlohmann::json& context,
                                 LlmCallFn llm)
    : PluginInstance(plugin, doc, params_pointer, context, std::move(llm)),
      controller_(plugin.descriptor->kind == ARCMAS_KIND_CONTROLLER) {
  if (controller_)
    controller_vt_ = copied_vtable<arcmas_controller_vtable>();
  else
    orchestrator_vt_ = copied_vtable<arcmas_orchestrator_vtable>();
}

nlohmann::json ArbiterInstance::describe() const {
  const char* text =
      controller_ ? controller_vt_.describe(handle_) : orchestrator_vt_.describe(handle_);
  return parse_described(text, plugin_name());
}

void ArbiterInstance::arbitrate(const arcmas_arbitration_input& in,
                                arcmas_arbitration_output& out) const {
  if (controller_)
    check(controller_vt_.step(handle_, &in, &out), "step");
  else
    check(orchestrator_vt_.arbitrate(handle_, &in, &out), "arbitrate");
}

void ArbiterInstance::conditioned(int32_t* stage, std::size_t n_mv) const {
  auto fn = controller_ ? controller_vt_.conditioned : orchestrator_vt_.conditioned;
  std::fill(stage, stage + n_mv, -1);
  if (fn) check(fn(handle_, stage, n_mv), "conditioned");
}

std::string_view ArbiterInstance::record() const {
  auto fn = controller_ ? controller_vt_.record : orchestrator_vt_.record;
  return checked_object(fn ? fn(handle_) : nullptr, plugin_name());
}

nlohmann::json ArbiterInstance::counters() const {
  if (!controller_ || !controller_vt_.counters) return nlohmann::json::object();
  return parse_described(controller_vt_.counters(handle_), plugin_name());
}

nlohmann::json ArbiterInstance::tunables() const {
  if (!has_tunables()) throw RunError(fmt::format("plugin '{}' declares no tunables", plugin_name()));
  const nlohmann::json t = parse_described(orchestrator_vt_.tunables(handle_), plugin_name());
  if (!t.is_object() || !t.contains("tunables") || !t.at("tunables").is_array())
    throw RunError(fmt::format("plugin '{}': tunables() must return {{\"tunables\": [...]}}", plugin_name()));
  for (const auto& e : t.at("tunables"))
    if (!e.is_object() || !e.contains("name") || !e.at("name").is_string() || !e.contains("min") ||
        !e.at("min").is_number() || !e.contains("max") || !e.at("max").is_number() || !e.contains("value") ||
        !e.at("value").is_number())
      throw RunError(fmt::format("plugin '{}': each tunable needs a name and numbers min, max and value; got {}",
                                 plugin_name(), e.dump()));
  return t;
}

std::string ArbiterInstance::set_tunables(const std::string& update) const {
  if (!has_tunables()) throw RunError(fmt::format("plugin '{}' declares no tunables", plugin_name()));
  const int32_t status = orchestrator_vt_.set_tunables(handle_, update.c_str());
  if (status == ARCMAS_OK) return {};
  if (status == ARCMAS_FATAL) check(status, "set_tunables");
  const char* why = last_error();
  return why && *why ? why : "rejected, no reason given";
}

std::string SupervisorInstance::tick(SimTime t, const std::string& snapshot) const {
  const char* answer = nullptr;
  check(vt_.tick(handle_, t, snapshot.c_str(), &answer), "tick");
  if (!answer) throw RunError(fmt::format("plugin '{}' tick() gave no answer", plugin_name()));
  return answer;
}

std::string_view SupervisorInstance::record() const {
  return checked_object(vt_.record ? vt_.record(handle_) : nullptr, plugin_name());
}

nlohmann::json SupervisorInstance::counters() const {
  if (!vt_.counters) return nlohmann::json::object();
  return parse_described(vt_.counters(handle_), plugin_name());
}

arcmas_llm_reply2 LlmInstance::complete(const std::string& request) const {
  arcmas_llm_reply2 reply{sizeof(arcmas_llm_reply2), ARCMAS_ERROR, ARCMAS_LLM_REASON_NONE, "", "", 0.0, 0, nullptr,
                          "", 0.0, -1, -1, 0};
  if (vt_.complete2) {
    vt_.complete2(handle_, request.c_str(), &reply);
  } else {
    arcmas_llm_reply old{ARCMAS_ERROR, "", "", 0.0, 0, nullptr};
    vt_.complete(handle_, request.c_str(), &old);
    reply.status = old.status;
    reply.text = old.text;
    reply.error = old.error;
    reply.latency_s = old.latency_s;
    reply.attempts = old.attempts;
  }
  if (!reply.text) reply.text = "";
  if (!reply.error) reply.error = "";
  // A failure without a code (a plugin built before them, or one that left
  // it out) has the reason its text names.
  if (reply.status == ARCMAS_ERROR)
    reply.reason = sdk::llm::code_of(sdk::llm::reason_of(reply));
  else
    reply.reason = ARCMAS_LLM_REASON_NONE;
  return reply;
}

}  // namespace arcmas

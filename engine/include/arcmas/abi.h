/**
 * @file abi.h
 * @brief The C boundary between the arcmas host and its plugins.
 *
 * This is the narrow waist of the hourglass: every plugin shared object
 * exports one function, ::arcmas_plugin_entry, which returns a pointer to a
 * static ::arcmas_plugin_descriptor. Only C types, numbers and UTF-8 strings
 * (JSON where structure is needed) cross this boundary; no function may let
 * an exception escape. The host checks @c abi_version, @c struct_size,
 * @c kind and @c vtable_size before it touches anything else.
 *
 * Plugin authors normally do not write against this header directly: the
 * header-only C++ SDK in <arcmas/plugin.hpp> builds the descriptor from
 * an ordinary class. A plugin may also be written in plain C against it.
 *
 * How the ABI grows without breaking plugins already built
 *
 * There is one major version, ::ARCMAS_ABI_VERSION. It changes only when a
 * plugin built against the previous header could no longer work; anything
 * else grows in place:
 *
 *  - Fields of ::arcmas_plugin_descriptor and functions of a vtable are only
 *    ever appended: never removed, reordered or retyped.
 *  - A plugin reports the sizes it was compiled with (@c struct_size,
 *    @c vtable_size). The host accepts any size at least the minimum for that
 *    struct (ARCMAS_DESCRIPTOR_MIN_SIZE, ARCMAS_<KIND>_VTABLE_MIN_SIZE): the
 *    oldest layout it supports, which reaches to the last required function.
 *    A smaller size is refused at load time.
 *  - A function that does not lie wholly within the plugin's @c vtable_size
 *    is absent, exactly as if it were NULL (a vtable holds function pointers
 *    only, so its size is a whole number of them). Hence every function past
 *    the minimum is optional, and so is every function appended later; adding
 *    a required one takes a new major version. Each vtable below says which
 *    of its functions are required (never NULL) and which are optional.
 *  - A size larger than the host's own layout is accepted: the plugin was
 *    built against a newer header, and the host ignores what it does not know.
 *  - ::arcmas_host grows by the same rule in the other direction: a plugin
 *    may use a member appended after the first layout only if the host's
 *    @c struct_size covers it (ARCMAS_HOST_HAS). The first layout ends at
 *    @c call_llm (ARCMAS_HOST_FIRST_SIZE); @c call_llm2 was appended after.
 *  - The structs handed over during calls (observation, proposal,
 *    arbitration input and output, ::arcmas_llm_reply) carry no size: they
 *    are fixed for a major version. Where one of them must carry more, a
 *    second struct that begins with its own @c struct_size takes its place,
 *    handed over through functions appended for it, while the old struct and
 *    its functions stay and are still served. ::arcmas_llm_reply2 is the
 *    first: it adds the failure's reason as a code (::arcmas_llm_reason),
 *    through arcmas_host::call_llm2 and arcmas_llm_vtable::complete2. Whoever
 *    allocates a sized struct sets @c struct_size to its own sizeof, and the
 *    other side writes only the members that size covers.
 *
 * Every function below that returns int32_t returns an ::arcmas_status. The
 * type is int32_t rather than the enum because C does not fix an enum's size.
 */
#ifndef ARCMAS_ABI_H
#define ARCMAS_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Bumped on any incompatible change of a struct or function below. */
#define ARCMAS_ABI_VERSION 1u
/** The name of the single symbol each plugin exports. */
#define ARCMAS_ENTRY_SYMBOL "arcmas_plugin_entry"

#if defined(__GNUC__)
#define ARCMAS_EXPORT __attribute__((visibility("default")))
#else
#define ARCMAS_EXPORT
#endif

/** What a plugin is; the host refuses a plugin of the wrong kind. */
typedef enum arcmas_kind {
  ARCMAS_KIND_PLANT = 1,
  ARCMAS_KIND_OPERATOR = 2,
  ARCMAS_KIND_ORCHESTRATOR = 3,
  ARCMAS_KIND_SUPERVISOR = 4,
  ARCMAS_KIND_CONTROLLER = 5,
  ARCMAS_KIND_LLM = 6
} arcmas_kind;

/** Outcome of every call that can fail: the int32_t those calls return. */
typedef enum arcmas_status {
  ARCMAS_OK = 0,
  ARCMAS_ERROR = 1,     /**< run-time failure; see last_error */
  ARCMAS_BAD_PARAM = 2, /**< bad configuration, already reported via param_error */
  ARCMAS_FATAL = 3      /**< the run cannot go on (e.g. a replay cassette has no answer) */
} arcmas_status;

typedef enum arcmas_log_level {
  ARCMAS_LOG_DEBUG = 0,
  ARCMAS_LOG_INFO = 1,
  ARCMAS_LOG_WARN = 2,
  ARCMAS_LOG_ERROR = 3
} arcmas_log_level;

/** Opaque plugin instance. */
typedef void* arcmas_instance;

/** A reply from an LLM backend, filled by the host for an operator. */
typedef struct arcmas_llm_reply {
  int32_t status;           /**< ARCMAS_OK; ARCMAS_ERROR (transport, timeout: the
                                 caller falls through); ARCMAS_FATAL (stop the run) */
  const char* text;         /**< raw response text; valid until the next call
                                 made from the same thread */
  const char* error;        /**< reason when status != ARCMAS_OK */
  double latency_s;         /**< latency the backend reports [s]: wall-clock for a
                                 live server, modelled for a stand-in */
  uint32_t attempts;        /**< requests sent, retries included */
  const char* request_hash; /**< set by the host: SHA-256 (hex) of the canonical request
                                 ("" in a reply2 whose caller set ARCMAS_LLM_CALL_HASH_UNREAD) */
} arcmas_llm_reply;

/** Why an LLM call failed, when it did: the fall-through reasons, in the
 *  order their counters are reported. The text of the reply's @c error says
 *  more, but the code alone decides the reason. */
typedef enum arcmas_llm_reason {
  ARCMAS_LLM_REASON_NONE = 0,           /**< none given: the call succeeded, or a
                                             failure left it to the error text */
  ARCMAS_LLM_REASON_TRANSPORT = 1,      /**< no exchange with the server */
  ARCMAS_LLM_REASON_TIMEOUT = 2,        /**< no answer in time */
  ARCMAS_LLM_REASON_HTTP_STATUS = 3,    /**< the server answered with an HTTP error */
  ARCMAS_LLM_REASON_MALFORMED_JSON = 4, /**< the answer is not the JSON expected */
  ARCMAS_LLM_REASON_SCHEMA = 5,         /**< the answer breaks its schema */
  ARCMAS_LLM_REASON_OUT_OF_RANGE = 6,   /**< a value of the answer is out of range */
  ARCMAS_LLM_REASON_TOO_LARGE = 7       /**< the answer exceeds the size allowed */
} arcmas_llm_reason;

/** An LLM reply that knows its size and carries the failure's reason as a
 *  code: the reply of call_llm2 and complete2. The caller allocates it and
 *  sets @c struct_size to sizeof(arcmas_llm_reply2) as it compiled it; the
 *  answering side writes only the members that size covers. The other
 *  members mean what they mean in ::arcmas_llm_reply. */
typedef struct arcmas_llm_reply2 {
  uint32_t struct_size; /**< set by the caller */
  int32_t status;       /**< as arcmas_llm_reply::status */
  int32_t reason;       /**< an arcmas_llm_reason; set when status is
                             ARCMAS_ERROR, else ARCMAS_LLM_REASON_NONE */
  const char* text;
  const char* error;
  double latency_s;
  uint32_t attempts;
  const char* request_hash;
  /* Appended after the first layout (which ends at request_hash): a member
   * is read or written only where the reply's struct_size covers it
   * (ARCMAS_LLM_REPLY2_HAS). */
  const char* endpoint; /**< the base URL that answered, for a backend with
                             endpoints ("" or NULL: none to name) */
  double queue_wait_s;  /**< wall time the request waited for a free slot of
                             its endpoints before it was sent [s]; the poll's
                             deadline does not count it */
  /** The prompt's tokens as the server counted them, -1 where the answer
   *  does not say (a backend's reply to the host only). */
  int64_t prompt_tokens;
  /** Of those, the tokens the server took from its prompt cache instead of
   *  evaluating them, -1 where the answer does not say. */
  int64_t cached_tokens;
  /** Set by the caller of arcmas_host::call_llm2 before the call, read by
   *  the host (0 where struct_size does not cover it): ARCMAS_LLM_CALL_*
   *  bits. A backend's complete2 leaves it alone. */
  uint32_t call_flags;
} arcmas_llm_reply2;

/** A call_flags bit: the caller will not read this reply's request_hash,
 *  so the host may leave it "" and take the hash off the simulation thread
 *  (the cassette records it as always). An agent that reads the hash only
 *  for its per-poll record may set it when the host does not keep that
 *  record (sdk::Context::records_kept() false), as the llm agent does. */
#define ARCMAS_LLM_CALL_HASH_UNREAD 1u

/** The size of arcmas_llm_reply2's first layout (up to @c request_hash):
 *  the smallest a caller may hand over. */
#define ARCMAS_LLM_REPLY2_FIRST_SIZE (offsetof(arcmas_llm_reply2, request_hash) + sizeof(const char*))
/** Whether a reply2 of size @p size covers @p member. */
#define ARCMAS_LLM_REPLY2_HAS(size, member) \
  ((size) >= offsetof(arcmas_llm_reply2, member) + sizeof(((arcmas_llm_reply2*)0)->member))

/** Services the host offers a plugin; passed to create(). */
typedef struct arcmas_host {
  uint32_t struct_size; /**< sizeof(arcmas_host) as compiled by the host */
  void* ctx;
  /** Log a preformatted UTF-8 message. */
  void (*log)(void* ctx, int32_t level, const char* message);
  /** Report a bad parameter: @p key is a dotted path inside the plugin's
   *  params (e.g. "stages.2.agents"); the host maps it to file:line:col. */
  void (*param_error)(void* ctx, const char* key, const char* message);
  /** Ask the LLM backend named @p backend to answer @p request_json. */
  int32_t (*call_llm)(void* ctx, const char* backend, const char* request_json,
                      arcmas_llm_reply* reply);
  /* ---- appended after the first layout: use only if ARCMAS_HOST_HAS ---- */
  /** As call_llm, with a sized reply that carries the reason as a code. A
   *  host that has it still serves call_llm, whose error text then begins
   *  with the reason's name wherever the text alone would be read as
   *  another reason. */
  int32_t (*call_llm2)(void* ctx, const char* backend, const char* request_json,
                       arcmas_llm_reply2* reply);
} arcmas_host;

/** The size of the first layout of ::arcmas_host (up to and with call_llm). */
#define ARCMAS_HOST_FIRST_SIZE offsetof(arcmas_host, call_llm2)
/** Whether the host table @p host (a pointer) reaches to @p member: its
 *  struct_size covers the member whole, and the member is set. */
#define ARCMAS_HOST_HAS(host, member)                                               \
  ((host)->struct_size >= offsetof(arcmas_host, member) + sizeof((host)->member) && \
   (host)->member != NULL)

/* ---- plant ------------------------------------------------------------ */

/** What a plant says after completed_step. Fixed for this major version. */
typedef struct arcmas_plant_step {
  /** Nonzero: the plant asks for an event at the step's end; the host
   *  calls event_update there and restarts its integrator, as at a state
   *  event. */
  int32_t enter_event_mode;
  /** Nonzero: the model asks to end the run; the run fails with the
   *  plant's last error. */
  int32_t terminate;
} arcmas_plant_step;

/** What a plant says after event_update. Fixed for this major version. */
typedef struct arcmas_plant_event {
  /** Nonzero: x was reset; the host restarts its integrator from it. */
  int32_t states_changed;
  /** Nonzero: next_time_s holds the plant's next time event (a time > t);
   *  the host stops the integration there and calls event_update. Each
   *  reply replaces the one before, so a plant repeats its next time event
   *  in every reply (also after a state event); zero cancels it. The time
   *  is taken as the exact double, not rounded to the engine's
   *  microsecond clock; one that equals an instant of the run is handled
   *  before that instant's samples, which see the plant after it. */
  int32_t has_next_time;
  double next_time_s;
  /** Nonzero: the model asks to end the run; the run fails with the
   *  plant's last error as its message ("no reason given" without one). */
  int32_t terminate;
} arcmas_plant_event;

typedef struct arcmas_plant_vtable {
  /** Required. JSON: {"states":[{"name","unit"}], "inputs":[{"name","unit",
   *  "min","max"}], "disturbances":[{"name","unit","nominal"}]}. Owned by
   *  the instance.
   *  An input's "min" and "max" are the range it moves over, in its unit
   *  (e.g. 0 and 100 for a %, 0 and 10 for a pump voltage): the agents'
   *  clips and slew limits and the mv_hours and energy metrics use it.
   *  Give both or neither; without them the host warns and assumes 0 to 100.
   *  The host clips every command to a declared range before the plant gets
   *  it (and counts it); a range not declared is not enforced.
   *  An input may give "nominal": the command it starts at when the
   *  scenario gives its actuator no initial value (within the range);
   *  without one, such a scenario is refused.
   *  Any entry may give "format", the {fmt} spec (without braces, e.g.
   *  ".1f", ".3g") prompts print its value with; default ".4g".
   *  A state may also give "guess" (where the host's steady-state solve
   *  starts; default 0), "scale" (its typical size, against which that
   *  solve's convergence is judged; default max(1, |guess|)), and "min" and
   *  "max" (a solved steady state outside them is refused). Any other key
   *  of a state, input or disturbance is an error. "steady_state": false at the top level says the plant has
   *  none to solve for (e.g. a pure integrator): the scenario must then give
   *  every state under plant.initial. The top level may also say "outputs",
   *  "event_indicators" and "stepping" (see the optional functions below). */
  const char* (*describe)(arcmas_instance);
  /** Required. dx/dt at time t [s] for states x, applied inputs u,
   *  disturbances d. */
  int32_t (*derivatives)(arcmas_instance, double t, const double* x, const double* u,
                         const double* d, double* dxdt);
  /** Optional: the Jacobian of dx/dt with respect to the states and then the
   *  inputs, row-major n_states x (n_states + n_inputs). This pointer alone
   *  says whether the plant has an analytic Jacobian; when it is NULL (or
   *  absent) a solver that needs one uses finite differences. (For plugins
   *  built with the first SDK, which always set it, the host still honours
   *  a describe() that says "jacobian": false.) */
  int32_t (*jacobian)(arcmas_instance, double t, const double* x, const double* u,
                      const double* d, double* jac_row_major);

  /* Appended for plants that are more than a set of ODEs (e.g. an FMU):
   * outputs that are not states, events, and a plant that steps itself.
   * All optional; a plant without them is integrated as before. */

  /** Optional: signals that are not states. describe() lists them under
   *  "outputs": [{"name","unit"}] (an entry may give "format", "min",
   *  "max"); this writes one value per listed output at (t, x, u, d), in
   *  that order. The host calls it at every sample, after the states at
   *  that time are known; the outputs then are signals beside the states
   *  everywhere (observations, noise, trajectory columns <name> and
   *  <name>_meas, metrics, figures, prompts). Present exactly when
   *  describe() lists outputs. */
  int32_t (*outputs)(arcmas_instance, double t, const double* x, const double* u,
                     const double* d, double* y);
  /** Optional: event indicators. describe() gives their number as
   *  "event_indicators": n (default 0); n > 0 needs event_update too. A
   *  state event is due where any z_i changes sides (z_i > 0 against
   *  z_i <= 0) between two points of the integration; the host locates it
   *  (CVODE's and ARKODE's root-finding, a bisection to 1e-10 s for the
   *  fixed-step methods) and calls event_update there. */
  int32_t (*event_indicators)(arcmas_instance, double t, const double* x, const double* u,
                              const double* d, double* z);
  /** Optional: handle an event at time t: a state event the host located,
   *  a time event the plant asked for, or the first call, once, at the
   *  run's start time before the first sample (where a plant reports its
   *  first time event). The plant may reset its states in x in place and
   *  fills @p event. The host restarts its integrator after every event,
   *  whether or not the states changed (the derivatives may jump there). */
  int32_t (*event_update)(arcmas_instance, double t, double* x, const double* u,
                          const double* d, arcmas_plant_event* event);
  /** Optional: a plant that advances itself (co-simulation). describe()
   *  says "stepping": "self"; the host then never integrates the states,
   *  never calls derivatives (which must still be present and may fail),
   *  and asks the plant to go from t to t + h with the inputs u and
   *  disturbances d held over the step; the plant writes its states at
   *  t + h into x. The host gives no actuator lag to such a plant: a lag
   *  the scenario declares for it is refused (a plant that needs one
   *  models it itself). The steps lie on the grid of the scenario's
   *  plant.communication_step (default: the sample period, which it must
   *  divide); one may be shorter where a disturbance changes off that grid.
   *  Such a plant handles its own events inside its steps: it declares no
   *  event indicators and the host calls no event_update. It has no steady
   *  state: a state not given under plant.initial starts at its describe()
   *  "guess" (an FMU's start value), and one with neither is refused. A
   *  failing step fails the run naming the plant, do_step, the time and
   *  the plant's last error. Present exactly when describe() says "stepping":
   *  "self". */
  int32_t (*do_step)(arcmas_instance, double t, double h, double* x, const double* u,
                     const double* d);
  /** Optional: an integrator step was accepted at its end t, with states x
   *  (the FMI model-exchange "completed integrator step"). describe() says
   *  "completed_steps": true to have the host call it, after every step
   *  its solver accepts (each internal step of CVODE and ARKODE, each step
   *  of the fixed-step methods) and at each located state event before
   *  event_update; never for a trial step of a bisection. The plant may
   *  ask for an event there or for the end of the run (@p step). Present
   *  when describe() says "completed_steps": true. */
  int32_t (*completed_step)(arcmas_instance, double t, const double* x, const double* u,
                            const double* d, arcmas_plant_step* step);
} arcmas_plant_vtable;


/** The oldest plant vtable the host accepts: describe and derivatives. */
#define ARCMAS_PLANT_VTABLE_MIN_SIZE offsetof(arcmas_plant_vtable, jacobian)

/* ---- operator --------------------------------------------------------- */

/** What an operator sees at a poll. Indices follow context "signals". */
typedef struct arcmas_observation {
  int64_t t_us;
  const double* signals; /**< measured CVs, disturbances and schedule values */
  size_t n_signals;
} arcmas_observation;

/** An operator's answer. The string belongs to the instance and stays valid
 *  until its next call. */
typedef struct arcmas_proposal {
  double u;              /**< requested MV value [%] */
  int32_t mode;          /**< agent-defined mode code, or -1 if none */
  const char* mode_name; /**< e.g. "IDLE"; may be NULL */
} arcmas_proposal;

typedef struct arcmas_operator_vtable {
  /** Required. JSON: {"log":"every_poll"|"on_change", "concurrent": true|false};
   *  may be "{}". Agents marked concurrent that are due at the same instant
   *  are polled in parallel threads (their results are still applied in
   *  declaration order); such an agent must not share mutable state.
   *  Optional keys: "may_block" (false: a poll never waits on I/O of its
   *  own, only on the LLM calls it makes through the host; the host then
   *  polls it on the simulation thread unless a backend its params name may
   *  wait, and only agents that may wait go to the worker threads; absent or
   *  true: a concurrent agent is polled on a worker thread), "cv" (the
   *  signal it controls), "reports_mode" (false:
   *  it reports no mode) and, for an agent that defends one constraint,
   *  "constraint" ("lower"|"upper"), "u_idle", "u_saturate" and
   *  "request_range" ([lo, hi], where every request lies), with which
   *  `arcmas design check` judges its place in a selector chain. */
  const char* (*describe)(arcmas_instance);
  /** Required. */
  int32_t (*propose)(arcmas_instance, const arcmas_observation*, arcmas_proposal*);
  /** Required. The value actually applied to this agent's MV after selection
   *  and clip, before the actuator lag (for back-calculation / tracking). */
  int32_t (*applied)(arcmas_instance, int64_t t_us, double u_applied);
  /** Optional. Extra fields (a JSON object) describing the last proposal.
   *  Called only when the host writes a log line, so it may be costly. */
  const char* (*record)(arcmas_instance);
  /** Optional. Run totals as a flat JSON object {name: number} (e.g.
   *  fall-throughs); the host sums them over agents into metrics.json. */
  const char* (*counters)(arcmas_instance);
} arcmas_operator_vtable;

/** The oldest operator vtable the host accepts: describe, propose, applied. */
#define ARCMAS_OPERATOR_VTABLE_MIN_SIZE offsetof(arcmas_operator_vtable, record)

/* ---- orchestrator and controller ---------------------------------------- */

typedef struct arcmas_arbitration_input {
  int64_t t_us;
  const double* proposals; /**< one per agent, in declaration order (held values) */
  size_t n_proposals;
  const double* signals; /**< as in arcmas_observation */
  size_t n_signals;
} arcmas_arbitration_input;

typedef struct arcmas_arbitration_output {
  double* mv;      /**< one per MV, in the order of the plant's inputs */
  int32_t* winner; /**< per MV: index into describe()'s "elements" of the
                        element whose request reaches the MV (an agent, a
                        loop, an init), never a conditioning stage */
  size_t n_mv;
} arcmas_arbitration_output;

/*
 * Conditioning stages. An arbiter may shape the winner's request after the
 * selection (a clip to the MV's range, a rate limit): such a stage changes
 * the value but requests nothing of its own, so it is not a winner. The
 * arbiter names these stages in describe() as {"elements": [...],
 * "conditioning": [names...]}, each name also one of "elements", and reports
 * per MV which of them changed the value through the optional `conditioned`
 * function. The host counts a winner that is a conditioning stage (a plugin
 * written before this rule) as no change of winner.
 */

typedef struct arcmas_orchestrator_vtable {
  /** Required. JSON: {"elements":[names...], "conditioning":[names...]}
   *  naming what may win an MV and, optionally, which of those elements are
   *  conditioning stages. */
  const char* (*describe)(arcmas_instance);
  /** Required. */
  int32_t (*arbitrate)(arcmas_instance, const arcmas_arbitration_input*,
                       arcmas_arbitration_output*);
  /** Optional. Extra log fields for the last arbitration (JSON object). */
  const char* (*record)(arcmas_instance);
  /** Optional. For the last arbitration, per MV (n_mv of them): the index
   *  into describe()'s "elements" of the conditioning stage that changed the
   *  value (the last one if several did), or -1 if none did. Absent: the
   *  host records -1 for every MV. */
  int32_t (*conditioned)(arcmas_instance, int32_t* stage, size_t n_mv);
  /** Optional. The parameters a supervisor may change, as JSON:
   *  {"tunables":[{"name","unit","min","max","value","description"}]}, where
   *  [min, max] bounds every update and "value" is the one in force (the
   *  YAML starting value may lie outside [min, max], e.g. 0 for off). Owned
   *  by the instance, valid until its next call. Absent or NULL: nothing is
   *  tunable. */
  const char* (*tunables)(arcmas_instance);
  /** Optional (present whenever tunables is). Apply an update, a JSON object
   *  {name: number} naming some of the tunables. All or nothing: an unknown
   *  name, a value that is not a finite number or lies outside [min, max]
   *  rejects the whole update, returns ARCMAS_BAD_PARAM with the reason in
   *  last_error, and leaves every parameter as it was. Called only between
   *  arbitrations. No tunable may change the priority order of the network. */
  int32_t (*set_tunables)(arcmas_instance, const char* update_json);
} arcmas_orchestrator_vtable;

/** The oldest orchestrator vtable the host accepts: describe, arbitrate. */
#define ARCMAS_ORCHESTRATOR_VTABLE_MIN_SIZE offsetof(arcmas_orchestrator_vtable, record)

/** A monolith: reads signals, sets every MV itself (n_proposals is 0). */
typedef struct arcmas_controller_vtable {
  /** Required. As the orchestrator's; a controller that asks an LLM less
   *  often than it steps may add "llm_period_s": the seconds between two
   *  calls, which the host's estimate of a run's LLM calls reads (without
   *  it, a call a step). */
  const char* (*describe)(arcmas_instance);
  /** Required. */
  int32_t (*step)(arcmas_instance, const arcmas_arbitration_input*,
                  arcmas_arbitration_output*);
  /** Optional. Extra log fields for the last step (JSON object). */
  const char* (*record)(arcmas_instance);
  /** Optional. As the orchestrator's, for the last step. */
  int32_t (*conditioned)(arcmas_instance, int32_t* stage, size_t n_mv);
  /** Optional. Run totals as a flat JSON object {name: number} (e.g.
   *  fall-throughs); they reach metrics.json. */
  const char* (*counters)(arcmas_instance);
  /** Optional. 1 when the last step is worth a line of its own in the run's
   *  controller.jsonl (e.g. it asked an LLM), else 0. The host writes that
   *  line, with the MVs applied after its conditioning and record(), only
   *  for a controller that has this function. */
  int32_t (*log_step)(arcmas_instance);
} arcmas_controller_vtable;

/** The oldest controller vtable the host accepts: describe, step. */
#define ARCMAS_CONTROLLER_VTABLE_MIN_SIZE offsetof(arcmas_controller_vtable, record)

/* ---- supervisor ------------------------------------------------------- */

/*
 * A supervisor ticks every supervisory_period. It is given a snapshot the
 * host builds (schemas/supervisor_snapshot.schema.json: time, measured CVs
 * and their rates, the binding stage per MV, the orchestrator's tunables in
 * force, the regime it reported last, and a table of the agents; never an
 * operator's rationale) and answers with parameters for the orchestrator.
 * It has no path to an MV: the host passes its parameters to the
 * orchestrator's set_tunables, which bounds them.
 */
typedef struct arcmas_supervisor_vtable {
  /** Required. Answer one tick with JSON
   *  {"regime": string, "parameters": {name: number}, "rationale": string}
   *  to propose an update, or {"keep": true, "reason": string} to keep the
   *  parameters in force (e.g. the LLM answer failed, was late or invalid;
   *  the host counts it as a fall-through). The string belongs to the
   *  instance and stays valid until its next call. */
  int32_t (*tick)(arcmas_instance, int64_t t_us, const char* snapshot_json,
                  const char** answer_json);
  /** Optional. Extra log fields for the last tick (JSON object). */
  const char* (*record)(arcmas_instance);
  /** Optional. Run totals as a flat JSON object {name: number}. */
  const char* (*counters)(arcmas_instance);
} arcmas_supervisor_vtable;

/** The oldest supervisor vtable the host accepts: tick. */
#define ARCMAS_SUPERVISOR_VTABLE_MIN_SIZE offsetof(arcmas_supervisor_vtable, record)

/* ---- llm backend -------------------------------------------------------- */

typedef struct arcmas_llm_vtable {
  /** Required. Answer one canonical request (JSON with "messages", "schema",
   *  ...). Called from several threads at once: must be thread-safe. */
  int32_t (*complete)(arcmas_instance, const char* request_json, arcmas_llm_reply*);
  /** Optional. As complete, with a sized reply that carries a failure's
   *  reason as a code. The host calls it instead of complete when present;
   *  without it, the host reads the reason from the error text. */
  int32_t (*complete2)(arcmas_instance, const char* request_json, arcmas_llm_reply2*);
} arcmas_llm_vtable;

/** The oldest LLM vtable the host accepts: complete. */
#define ARCMAS_LLM_VTABLE_MIN_SIZE offsetof(arcmas_llm_vtable, complete2)

/* ---- descriptor --------------------------------------------------------- */

/** name, create, destroy, last_error and vtable are required (never NULL). */
typedef struct arcmas_plugin_descriptor {
  uint32_t abi_version;     /**< ARCMAS_ABI_VERSION */
  uint32_t struct_size;     /**< sizeof(arcmas_plugin_descriptor) as compiled */
  uint32_t kind;            /**< an arcmas_kind */
  const char* name;         /**< the name YAML uses, e.g. "pi" */
  const char* version;      /**< the plugin's own version */
  const char* param_schema; /**< JSON Schema of "params", or NULL for none */
  /** Build an instance from its params (JSON, with the defaults of
   *  param_schema filled in) and the host's context (JSON; what each kind
   *  receives is specified in schemas/context.schema.json and read by
   *  sdk::Context). Returns NULL on failure after reporting through
   *  host->param_error or host->log. */
  arcmas_instance (*create)(const arcmas_host* host, const char* params_json,
                            const char* context_json);
  void (*destroy)(arcmas_instance);
  /** Message of the last failed call on this instance. */
  const char* (*last_error)(arcmas_instance);
  const void* vtable;   /**< the kind's vtable */
  uint32_t vtable_size; /**< sizeof that vtable as compiled */
} arcmas_plugin_descriptor;

/** The oldest descriptor the host accepts: the first layout, whole, as
 *  nothing has been appended to it yet. Once a field is, this stays at the
 *  first layout's size and the host reads the new field only when struct_size
 *  covers it. A new field starts at or after that size, never in the first
 *  layout's tail padding, which an older plugin counts in struct_size but
 *  does not set. */
#define ARCMAS_DESCRIPTOR_MIN_SIZE sizeof(arcmas_plugin_descriptor)

typedef const arcmas_plugin_descriptor* (*arcmas_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* ARCMAS_ABI_H */

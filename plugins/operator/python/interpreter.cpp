#include "interpreter.hpp"

#include <dlfcn.h>

#include <chrono>
#include <mutex>
#include <stdexcept>

#include <pybind11/embed.h>

namespace arcmas::plugins::python {

namespace {

// libpython, loaded RTLD_LOCAL with this plugin, made global in place.
void promote_libpython() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&Py_IsInitialized), &info) == 0 || !info.dli_fname) return;
  // A handle kept for the process's life: the library must never go.
  (void)dlopen(info.dli_fname, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD);
}

InterpreterStart start() {
  InterpreterStart out;
  if (Py_IsInitialized()) return out;  // the host is Python: its interpreter serves
  const auto t0 = std::chrono::steady_clock::now();
  promote_libpython();
  PyConfig config;
  PyConfig_InitPythonConfig(&config);
  config.install_signal_handlers = 0;
  config.use_hash_seed = 1;
  config.hash_seed = 0;
  config.parse_argv = 0;
  // pybind11 takes the config and clears it.
  pybind11::initialize_interpreter(&config, 0, nullptr, /*add_program_dir_to_path=*/false);
  // The thread that started Python holds its lock; give it back, so that
  // whichever thread polls an agent can take it.
  (void)PyEval_SaveThread();
  out.started_here = true;
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

InterpreterStart ensure_interpreter() {
  static std::mutex mutex;
  static bool done = false;
  static InterpreterStart first;
  std::lock_guard<std::mutex> lock(mutex);
  if (done) return InterpreterStart{};
  first = start();
  done = true;
  return first;
}

}  // namespace arcmas::plugins::python

/**
 * @file interpreter.hpp
 * @brief The Python interpreter the python operator runs its agents in:
 *        one per process, started at the first agent's creation, never
 *        finalised (the host never unloads a plugin mid-run, and Python
 *        cannot be restarted once finalised).
 */
#pragma once

#include <string>

namespace arcmas::plugins::python {

/** What ensure_interpreter() found. */
struct InterpreterStart {
  bool started_here{false};  ///< false: the host process runs Python already (e.g. python3 itself)
  double wall_s{0.0};        ///< the start-up's wall time; 0 when it was not started here
};

/** Make sure an interpreter runs, starting it on the first call unless the
 *  process already has one. When it starts one here: with a fixed string
 *  hash seed (so that the order of a set of strings, and anything that
 *  hashes text, is the same in every run), without Python's own signal
 *  handlers (the host keeps its own), and with libpython's symbols made
 *  global (the host loads plugins RTLD_LOCAL; Python's extension modules,
 *  math and json among them, expect to find those symbols). Afterwards no
 *  thread holds the interpreter lock: every call into Python takes it.
 *  Thread-safe; std::runtime_error if Python cannot be started. */
InterpreterStart ensure_interpreter();

}  // namespace arcmas::plugins::python

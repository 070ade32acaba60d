// libFuzzer harness for the YAML reader and the --set parser
// (engine/src/config/document.cpp). Every input is read twice: as the text
// of a YAML file, and as one --set assignment applied to a small document.
// A ConfigError is the expected answer to bad input; any other exception,
// a crash, a sanitizer report, a hang or a memory blow-up is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <string>

#include "base/errors.hpp"
#include "config/document.hpp"

namespace {

[[noreturn]] void finding(const char* where, const char* what) {
  std::fprintf(stderr, "%s threw something other than a ConfigError: %s\n", where, what);
  std::abort();
}

template <class F>
void expect_config_error_only(const char* where, F&& f) {
  try {
    f();
  } catch (const arcmas::ConfigError&) {
    // bad input, told as such
  } catch (const std::exception& e) {
    finding(where, e.what());
  } catch (...) {
    finding(where, "a non-standard exception");
  }
}

const char* const kBase =
    "scenario: fuzz\n"
    "duration: 1 h\n"
    "plant: {plugin: p, params: {a: 1, b: [1, 2]}}\n"
    "agents:\n"
    "  - {name: x, plugin: pi, params: {Kc: 1}}\n";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  expect_config_error_only("load_yaml_text", [&] { (void)arcmas::load_yaml_text(text, "fuzz.yaml"); });
  // A --set value is one line on a command line; longer inputs are files.
  if (size <= 4096) {
    expect_config_error_only("apply_override", [&] {
      arcmas::Document doc = arcmas::load_yaml_text(kBase, "base.yaml");
      arcmas::apply_override(doc, text);
    });
  }
  return 0;
}

/**
 * @file params.hpp
 * @brief Typed, checked access to a plugin's parameter document.
 *
 * The host has already validated the document against the plugin's JSON
 * Schema; these accessors add the checks a schema cannot express and turn a
 * violation into a ParamError whose key the host maps back to file:line:col.
 */
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "arcmas/duration.hpp"
#include "arcmas/schema_defaults.hpp"
#include "arcmas/time.hpp"
#include "arcmas/units.hpp"

namespace arcmas::sdk {

/** A bad parameter: @c key is a dotted path inside the plugin's params. */
class ParamError : public std::runtime_error {
 public:
  ParamError(std::string key, const std::string& message)
      : std::runtime_error(message), key_(std::move(key)) {}
  const std::string& key() const { return key_; }

 private:
  std::string key_;
};

/** A view of one object in the parameter document. */
class Params {
 public:
  explicit Params(nlohmann::json doc, std::string prefix = "")
      : doc_(std::move(doc)), prefix_(std::move(prefix)) {
    if (doc_.is_null()) doc_ = nlohmann::json::object();
  }

  bool has(const std::string& key) const { return doc_.is_object() && doc_.contains(key); }
  const nlohmann::json& raw() const { return doc_; }
  std::string path(const std::string& key) const {
    return prefix_.empty() ? key : prefix_ + "." + key;
  }

  double number(const std::string& key) const { return as_number(key, require(key)); }
  double number(const std::string& key, double fallback) const {
    return has(key) ? as_number(key, doc_.at(key)) : fallback;
  }
  /** A number that must be strictly positive. */
  double positive(const std::string& key) const { return checked_positive(key, number(key)); }
  double positive(const std::string& key, double fallback) const {
    return checked_positive(key, number(key, fallback));
  }

  /** A whole number in [min, max]: a JSON integer, or a number without a
   *  fraction (YAML and JSON writers may give 3 as 3.0). */
  std::int64_t integer(const std::string& key, std::int64_t fallback,
                       std::int64_t min = std::numeric_limits<std::int64_t>::min(),
                       std::int64_t max = std::numeric_limits<std::int64_t>::max()) const {
    if (!has(key)) return fallback;
    const auto& v = doc_.at(key);
    if (!v.is_number()) throw ParamError(path(key), "expected a number, got " + v.dump());
    std::optional<std::int64_t> n;
    if (v.is_number_unsigned()) {
      if (v.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        n = static_cast<std::int64_t>(v.get<std::uint64_t>());
    } else if (v.is_number_integer()) {
      n = v.get<std::int64_t>();
    } else {
      // 2^63 is the first double past the int64 range; casting it is undefined.
      constexpr double kLimit = 9223372036854775808.0;
      const double d = v.get<double>();
      if (d == std::floor(d) && d >= -kLimit && d < kLimit) n = static_cast<std::int64_t>(d);
    }
    if (!n || *n < min || *n > max) {
      constexpr auto lowest = std::numeric_limits<std::int64_t>::min();
      constexpr auto highest = std::numeric_limits<std::int64_t>::max();
      std::string expected = "expected a whole number";
      if (min != lowest && max != highest)
        expected += " between " + std::to_string(min) + " and " + std::to_string(max);
      else if (min != lowest)
        expected += " >= " + std::to_string(min);
      else if (max != highest)
        expected += " <= " + std::to_string(max);
      throw ParamError(path(key), expected + ", got " + v.dump());
    }
    return *n;
  }

  std::string string(const std::string& key) const { return as_string(key, require(key)); }
  std::string string(const std::string& key, const std::string& fallback) const {
    return has(key) ? as_string(key, doc_.at(key)) : fallback;
  }

  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    const auto& v = doc_.at(key);
    if (!v.is_boolean()) throw ParamError(path(key), "expected true or false");
    return v.get<bool>();
  }

  /** A duration: a number of seconds or a string such as "30 min". */
  SimTime duration(const std::string& key) const { return as_duration(key, require(key)); }
  SimTime duration(const std::string& key, SimTime fallback) const {
    return has(key) ? as_duration(key, doc_.at(key)) : fallback;
  }
  double duration_s(const std::string& key, double fallback_s) const {
    return has(key) ? to_seconds(as_duration(key, doc_.at(key))) : fallback_s;
  }

  /** This view with the keys it lacks filled from @p schema's defaults
   *  (see schema_defaults.hpp): a plugin created without the host, as in
   *  its unit tests, sees what the host would have given it. */
  Params with_defaults(const nlohmann::json& schema) const {
    return Params(sdk::with_defaults(doc_, schema), prefix_);
  }

  Params child(const std::string& key) const {
    return Params(has(key) ? doc_.at(key) : nlohmann::json::object(), path(key));
  }
  /** The elements of an array parameter, each as a Params with its index in the path. */
  std::vector<Params> list(const std::string& key) const {
    std::vector<Params> out;
    const auto& arr = require(key);
    if (!arr.is_array()) throw ParamError(path(key), "expected a list");
    for (std::size_t i = 0; i < arr.size(); ++i)
      out.emplace_back(arr[i], path(key) + "." + std::to_string(i));
    return out;
  }
  std::vector<std::string> strings(const std::string& key) const {
    std::vector<std::string> out;
    const auto& arr = require(key);
    if (!arr.is_array()) throw ParamError(path(key), "expected a list of names");
    for (std::size_t i = 0; i < arr.size(); ++i)
      out.push_back(as_string(key + "." + std::to_string(i), arr[i]));
    return out;
  }

 private:
  const nlohmann::json& require(const std::string& key) const {
    if (!has(key)) throw ParamError(path(key), "missing required parameter");
    return doc_.at(key);
  }
  double checked_positive(const std::string& key, double v) const {
    if (!(v > 0)) throw ParamError(path(key), "must be > 0, got " + nlohmann::json(v).dump());
    return v;
  }
  double as_number(const std::string& key, const nlohmann::json& v) const {
    if (!v.is_number()) throw ParamError(path(key), "expected a number, got " + v.dump());
    return v.get<double>();
  }
  std::string as_string(const std::string& key, const nlohmann::json& v) const {
    if (!v.is_string()) throw ParamError(path(key), "expected a string, got " + v.dump());
    return v.get<std::string>();
  }
  SimTime as_duration(const std::string& key, const nlohmann::json& v) const {
    if (auto d = duration_value(v)) return *d;
    throw ParamError(path(key), not_a_duration(v));
  }

  nlohmann::json doc_;
  std::string prefix_;
};

}  // namespace arcmas::sdk

// One field of the CSV files arcmas writes (trajectory.csv, runs.csv,
// summary.csv, table.csv), quoted as RFC 4180 says, so that a name holding
// a comma, a quote or a line break (a metric or schedule is named by its
// YAML key, which may hold anything) stays one field of its header.
#pragma once

#include <string>
#include <vector>

namespace arcmas {

/** @p s as it is, or in "..." with each " doubled when it holds a comma, a
 *  quote, a carriage return or a line feed. */
std::string csv_field(const std::string& s);

/** The fields of one line written with csv_field, unquoted. A quoted
 *  field's line break is not looked for: the caller splits lines. */
std::vector<std::string> csv_split(const std::string& line);

}  // namespace arcmas

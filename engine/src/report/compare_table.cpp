#include "report/compare_table.hpp"

#include <algorithm>
#include <stdexcept>

#include <fmt/format.h>
#include <fmt/ranges.h>

namespace arcmas {

namespace {

// Every digit that tells two doubles apart, and nothing more.
std::string exact(double v) { return fmt::format("{}", v); }

std::string seed_text(const std::vector<std::uint64_t>& seeds) {
  std::vector<std::string> s;
  for (auto x : seeds) s.push_back(std::to_string(x));
  return fmt::format("{}", fmt::join(s, ", "));
}

std::string notes(const TableRow& r) {
  if (r.failures.empty()) return "";
  return fmt::format("failed: {}", fmt::join(r.failures, "; "));
}

}  // namespace

std::string md_cell(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out;
}

Summary summarize(std::vector<double> v) {
  if (v.empty()) throw std::logic_error("summarize: no values");
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return {n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]), v.front(), v.back()};
}

std::string format_value(double v, const std::string& format) {
  std::string s = fmt::format(fmt::runtime("{:" + format + "}"), v);
  // "-0.00" says nothing "0.00" does not.
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string table_caption(const CompareTable& t) {
  const std::size_t n = t.seeds.size();
  if (n == 1)
    return fmt::format("Scenario {}, 1 seed ({}). Each cell is the value of that run.", t.scenario, t.seeds[0]);
  return fmt::format(
      "Scenario {}, {} seeds ({}). Each cell is the median [min–max] over the seeds whose run completed.",
      t.scenario, n, seed_text(t.seeds));
}

std::vector<std::vector<std::string>> display_cells(const CompareTable& t) {
  std::vector<std::vector<std::string>> out;
  std::vector<std::string> header = {"Architecture"};
  for (const auto& c : t.columns) header.push_back(c.header);
  header.insert(header.end(), {"Seeds", "LLM backends", "File", "Notes"});
  out.push_back(header);
  for (const auto& r : t.rows) {
    std::vector<std::string> row = {r.architecture};
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      if (r.completed == 0) {
        row.push_back("failed");
        continue;
      }
      const Summary s = summarize(r.values[c]);
      const auto& f = t.columns[c].format;
      row.push_back(r.completed == 1 ? format_value(s.median, f)
                                     : fmt::format("{} [{}–{}]", format_value(s.median, f),
                                                   format_value(s.min, f), format_value(s.max, f)));
    }
    row.push_back(fmt::format("{} of {}", r.completed, t.seeds.size()));
    row.push_back(r.backends);
    row.push_back(r.file);
    row.push_back(notes(r));
    out.push_back(row);
  }
  return out;
}

std::string table_markdown(const CompareTable& t) {
  const auto cells = display_cells(t);
  std::string out = fmt::format("{}\n\n", table_caption(t));
  for (std::size_t i = 0; i < cells.size(); ++i) {
    out += "|";
    for (const auto& c : cells[i]) out += fmt::format(" {} |", md_cell(c));
    out += "\n";
    if (i == 0) {
      out += "|";
      // Architecture and the text columns left, the numbers right.
      for (std::size_t c = 0; c < cells[i].size(); ++c)
        out += c == 0 || c > t.columns.size() ? " --- |" : " ---: |";
      out += "\n";
    }
  }
  std::vector<std::string> stand_ins;
  for (const auto& r : t.rows)
    for (const auto& p : r.stand_in ? r.stand_in_plugins : std::vector<std::string>{})
      if (std::find(stand_ins.begin(), stand_ins.end(), p) == stand_ins.end()) stand_ins.push_back(p);
  if (!stand_ins.empty()) out += "\n";
  for (const auto& p : stand_ins)
    out += fmt::format(
        "{0} (stand-in): answered by the {0} LLM backend, a deterministic offline stand-in, "
        "not by a language model.\n",
        p);
  return out;
}

std::string table_csv(const CompareTable& t) {
  std::vector<std::string> header = {"architecture", "file", "backends", "stand_in", "seeds", "completed"};
  for (const auto& c : t.columns)
    for (const char* part : {"median", "min", "max"}) header.push_back(csv_field(c.metric + "_" + part));
  header.push_back("failures");
  std::string out = fmt::format("{}\n", fmt::join(header, ","));
  for (const auto& r : t.rows) {
    std::vector<std::string> row = {csv_field(r.architecture), csv_field(r.file), csv_field(r.backends),
                                    r.stand_in ? "true" : "false", std::to_string(t.seeds.size()),
                                    std::to_string(r.completed)};
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      if (r.completed == 0) {
        row.insert(row.end(), {"", "", ""});
        continue;
      }
      const Summary s = summarize(r.values[c]);
      row.insert(row.end(), {exact(s.median), exact(s.min), exact(s.max)});
    }
    row.push_back(csv_field(fmt::format("{}", fmt::join(r.failures, "; "))));
    out += fmt::format("{}\n", fmt::join(row, ","));
  }
  return out;
}

}  // namespace arcmas

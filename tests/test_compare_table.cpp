// The compare table: medians and ranges, the cell text, the CSV's exact
// numbers and quoting, failed rows.
#include <catch2/catch.hpp>

#include "report/compare_table.hpp"
#include "report/report_html.hpp"
#include "test_support.hpp"

using namespace arcmas;

namespace {

CompareTable two_rows(std::vector<std::uint64_t> seeds) {
  CompareTable t;
  t.scenario = "s";
  t.seeds = std::move(seeds);
  t.columns = {{"x", "X [h]", ".2f", ""}, {"y", "y", ".3e", ""}};
  TableRow a;
  a.architecture = "a";
  a.file = "a.yaml";
  a.backends = "none (no LLM)";
  a.completed = t.seeds.size();
  for (std::size_t i = 0; i < t.seeds.size(); ++i) {
    a.values.resize(2);
    a.values[0].push_back(0.1 * static_cast<double>(i + 1) + 1.0 / 3);
    a.values[1].push_back(1e7 * static_cast<double>(3 - i));
  }
  TableRow b;
  b.architecture = "b";
  b.file = "b.yaml";
  b.backends = "operators: emulated (stand-in)";
  b.stand_in = true;
  b.stand_in_plugins = {"emulated"};
  b.values.resize(2);
  b.failures = {"seed 1: plugin 'p' failed, \"badly\""};
  t.rows = {a, b};
  return t;
}

}  // namespace

TEST_CASE("summaries: the median of an odd and an even count, min and max") {
  CHECK(summarize({3, 1, 2}).median == 2);
  const Summary s = summarize({4, 1, 3, 2});
  CHECK(s.median == 2.5);
  CHECK(s.min == 1);
  CHECK(s.max == 4);
  CHECK_THROWS(summarize({}));
}

TEST_CASE("cells: one seed is the value, several are median [min–max], a run-less row says failed") {
  const auto one = display_cells(two_rows({11}));
  CHECK(one[0] == std::vector<std::string>{"Architecture", "X [h]", "y", "Seeds", "LLM backends", "File", "Notes"});
  CHECK(one[1][1] == "0.43");
  CHECK(one[1][2] == "3.000e+07");
  CHECK(one[1][3] == "1 of 1");
  CHECK(one[2][1] == "failed");
  CHECK(one[2][6] == "failed: seed 1: plugin 'p' failed, \"badly\"");
  const auto three = display_cells(two_rows({1, 2, 3}));
  CHECK(three[1][1] == "0.53 [0.43–0.63]");
  CHECK(three[1][2] == "2.000e+07 [1.000e+07–3.000e+07]");
  CHECK(three[1][3] == "3 of 3");
  CHECK_THAT(table_caption(two_rows({1, 2, 3})), Catch::Contains("3 seeds (1, 2, 3)"));
  CHECK(format_value(-0.001, ".2f") == "0.00");
}

TEST_CASE("csv: every digit, median, min and max apart, failures quoted") {
  const auto t = two_rows({1, 2, 3});
  const auto rows = test::parse_csv(table_csv(t));
  REQUIRE(rows.size() == 3);
  CHECK(rows[0] == std::vector<std::string>{"architecture", "file", "backends", "stand_in", "seeds", "completed",
                                            "x_median", "x_min", "x_max", "y_median", "y_min", "y_max", "failures"});
  CHECK(std::stod(rows[1][6]) == t.rows[0].values[0][1]);
  CHECK(std::stod(rows[1][7]) == t.rows[0].values[0][0]);
  CHECK(std::stod(rows[1][8]) == t.rows[0].values[0][2]);
  CHECK(rows[2][3] == "true");
  CHECK(rows[2][5] == "0");
  CHECK(rows[2][6].empty());
  CHECK(rows[2][12] == "seed 1: plugin 'p' failed, \"badly\"");
}

TEST_CASE("csv: a metric named with a comma, a quote or < stays three columns of the header") {
  auto t = two_rows({1});
  t.columns[0].metric = "a,b";
  t.columns[1].metric = "say \"hi\" <x>";
  const std::string csv = table_csv(t);
  CHECK_THAT(csv, Catch::StartsWith("architecture,file,backends,stand_in,seeds,completed,\"a,b_median\",\"a,b_min\","
                                    "\"a,b_max\",\"say \"\"hi\"\" <x>_median\","));
  const auto rows = test::parse_csv(csv);
  REQUIRE(rows.size() == 3);
  CHECK(rows[0].size() == 13);
  CHECK(rows[0][6] == "a,b_median");
  CHECK(rows[0][11] == "say \"hi\" <x>_max");
  CHECK(rows[1].size() == 13);
}

TEST_CASE("markdown: the caption, the header rule, and a | in a cell escaped") {
  auto t = two_rows({11});
  t.rows[0].backends = "a|b";
  const std::string md = table_markdown(t);
  CHECK_THAT(md, Catch::StartsWith("Scenario s, 1 seed (11)."));
  CHECK_THAT(md, Catch::Contains("| Architecture | X [h] | y | Seeds |"));
  CHECK_THAT(md, Catch::Contains("| --- | ---: | ---: | --- |"));
  CHECK_THAT(md, Catch::Contains("a\\|b"));
  CHECK_THAT(md, Catch::EndsWith("emulated (stand-in): answered by the emulated LLM backend, a deterministic offline "
                                 "stand-in, not by a language model.\n"));
  t.rows[1].stand_in = false;
  CHECK_THAT(table_markdown(t), !Catch::Contains("offline stand-in"));
}

TEST_CASE("report page: base64 as RFC 4648 gives it, HTML escaped, a missing figure named") {
  CHECK(base64("") == "");
  CHECK(base64("f") == "Zg==");
  CHECK(base64("fo") == "Zm8=");
  CHECK(base64("foo") == "Zm9v");
  CHECK(base64("foobar") == "Zm9vYmFy");
  ReportPage page;
  page.table = two_rows({11});
  page.command_line = "arcmas compare <x> & y";
  page.engine_version = "9.9";
  page.figures = {{"overlay", "/nonexistent/overlay.png"}};
  const std::string h = report_html(page);
  CHECK_THAT(h, Catch::Contains("arcmas compare &lt;x&gt; &amp; y"));
  CHECK_THAT(h, Catch::Contains("Figure 'overlay' is missing"));
  CHECK_THAT(h, !Catch::Contains("Stand-in notice"));
  page.stand_in_roles = {"b: operators"};
  CHECK_THAT(report_html(page), Catch::Contains("Stand-in notice"));
}

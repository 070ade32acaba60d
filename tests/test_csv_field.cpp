// A CSV field as arcmas writes it (RFC 4180) and the split that reads it back.
#include <catch2/catch.hpp>

#include "output/csv_field.hpp"

using namespace arcmas;

TEST_CASE("csv field: quoted only when it holds a comma, a quote or a line break, and split gives it back") {
  CHECK(csv_field("T_min") == "T_min");
  CHECK(csv_field("a<b") == "a<b");
  CHECK(csv_field("") == "");
  CHECK(csv_field("a,b") == "\"a,b\"");
  CHECK(csv_field("say \"hi\"") == "\"say \"\"hi\"\"\"");
  CHECK(csv_field("a\nb") == "\"a\nb\"");
  CHECK(csv_field("a\rb") == "\"a\rb\"");
  const std::vector<std::string> names = {"t", "a,b", "say \"hi\"", "", "x<y", "\"", ","};
  std::string line;
  for (const auto& n : names) line += (line.empty() ? "" : ",") + csv_field(n);
  CHECK(line == "t,\"a,b\",\"say \"\"hi\"\"\",,x<y,\"\"\"\",\",\"");
  CHECK(csv_split(line) == names);
  CHECK(csv_split("1,2,") == std::vector<std::string>{"1", "2", ""});
  CHECK(csv_split("").empty());
}

// parse_seed_list: the --seeds forms, and the messages for bad ones.
#include <catch2/catch.hpp>

#include "base/errors.hpp"
#include "campaign/seed_list.hpp"

using arcmas::parse_seed_list;
using Seeds = std::vector<std::uint64_t>;

TEST_CASE("seed lists: single seeds, ranges and their combinations, in the order written, each once") {
  CHECK(parse_seed_list("7") == Seeds{7});
  CHECK(parse_seed_list("1-3") == Seeds{1, 2, 3});
  CHECK(parse_seed_list("1,4,7") == Seeds{1, 4, 7});
  CHECK(parse_seed_list("5-6,1,2-3") == Seeds{5, 6, 1, 2, 3});
  CHECK(parse_seed_list("3,1-4") == Seeds{3, 1, 2, 4});
  CHECK(parse_seed_list("0-0") == Seeds{0});
  CHECK(parse_seed_list("9223372036854775807") == Seeds{9223372036854775807ull});
}

TEST_CASE("seed lists: a bad list is one message naming the list and what is accepted") {
  using Catch::Contains;
  CHECK_THROWS_WITH(parse_seed_list(""), Contains("--seeds '': an empty item"));
  CHECK_THROWS_WITH(parse_seed_list("1,,2"), Contains("an empty item"));
  CHECK_THROWS_WITH(parse_seed_list("1,"), Contains("an empty item"));
  CHECK_THROWS_WITH(parse_seed_list("a"), Contains("'a' is not a whole number") && Contains("expected seeds from 0"));
  CHECK_THROWS_WITH(parse_seed_list("-1"), Contains("an empty item"));
  CHECK_THROWS_WITH(parse_seed_list("1-2-3"), Contains("'2-3' is not a whole number"));
  CHECK_THROWS_WITH(parse_seed_list("5-2"), Contains("the range 5-2 runs backwards"));
  CHECK_THROWS_WITH(parse_seed_list("9223372036854775808"), Contains("is too large"));
  CHECK_THROWS_WITH(parse_seed_list("0-99999"), Contains("more than 10000 seeds"));
  CHECK_THROWS_AS(parse_seed_list("x"), arcmas::ConfigError);
}

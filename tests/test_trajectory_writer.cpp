#include <catch2/catch.hpp>

#include "test_support.hpp"
#include "output/trajectory_writer.hpp"

using namespace arcmas;

TEST_CASE("the trajectory writer writes every row in order, winners by name") {
  test::TempDir tmp("traj-writer");
  const auto path = tmp.path() / "trajectory.csv";
  {
    TrajectoryWriter w(path, {"t", "x", "const", "u1_winner"}, 1, {"u0", "tc_5"});
    for (int i = 0; i < 10000; ++i) {
      const double values[3] = {2.0 * i, 0.1 * i, 50.0};
      const int32_t winner[1] = {i % 3 == 0 ? 1 : (i % 3 == 1 ? 0 : -1)};
      w.row(values, winner);
      if (i % 1000 == 0) w.tick();
    }
    w.flush();
    auto rows = test::read_csv(path);
    REQUIRE(rows.size() == 10001);
    CHECK(rows[0] == std::vector<std::string>{"t", "x", "const", "u1_winner"});
    CHECK(rows[1] == std::vector<std::string>{"0", "0", "50", "tc_5"});
    CHECK(rows[2] == std::vector<std::string>{"2", "0.1", "50", "u0"});
    CHECK(rows[3] == std::vector<std::string>{"4", "0.2", "50", ""});
    CHECK(rows[10000][0] == "19998");
  }
}

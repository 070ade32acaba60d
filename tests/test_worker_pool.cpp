#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "sim/worker_pool.hpp"

using arcmas::WorkerPool;

TEST_CASE("a batch runs every job in parallel and reports each failure in its place") {
  WorkerPool pool(4);
  for (int round = 0; round < 20; ++round) {
    std::vector<int> done(6, 0);
    std::vector<std::function<void()>> jobs;
    for (int i = 0; i < 6; ++i)
      jobs.emplace_back([&done, i] {
        if (i == 2 || i == 5) throw std::runtime_error("job " + std::to_string(i));
        done[static_cast<std::size_t>(i)] = i + 1;
      });
    auto errors = pool.run(jobs);
    REQUIRE(errors.size() == 6);
    CHECK(done == std::vector<int>{1, 2, 0, 4, 5, 0});
    for (int i = 0; i < 6; ++i) CHECK(static_cast<bool>(errors[static_cast<std::size_t>(i)]) == (i == 2 || i == 5));
    REQUIRE_THROWS_WITH(std::rethrow_exception(errors[2]), "job 2");
  }
}

TEST_CASE("four sleeping jobs on four threads take about one sleep") {
  WorkerPool pool(4);
  std::vector<std::function<void()>> jobs(4, [] { std::this_thread::sleep_for(std::chrono::milliseconds(200)); });
  const auto t0 = std::chrono::steady_clock::now();
  pool.run(jobs);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(s < 0.6);  // a loose bound: sequential would be 0.8 s
}

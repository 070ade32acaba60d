// report/run_index: a run output read in chunks of whole lines by offset,
// as `arcmas serve` answers them, while the file is still being written.
#include <catch2/catch.hpp>

#include <string>

#include "report/run_index.hpp"
#include "test_support.hpp"

using namespace arcmas;
using namespace arcmas::test;

TEST_CASE("run_index: chunks are whole lines from the offset, and the end is where the whole lines end") {
  TempDir tmp("run-index-chunks");
  write_file(tmp.path() / "supervisor.jsonl", "a\nbb\nccc\npartial");
  auto c = read_output_chunk(tmp.path(), "supervisor.jsonl", 0, 5);
  CHECK(c.text == "a\nbb\n");
  CHECK(c.next == 5);
  CHECK_FALSE(c.at_end);
  c = read_output_chunk(tmp.path(), "supervisor.jsonl", c.next, 5);
  CHECK(c.text == "ccc\n");
  CHECK(c.next == 9);
  CHECK_FALSE(c.at_end);
  // A torn last line is not sent, and nothing whole is left: the end, for now.
  c = read_output_chunk(tmp.path(), "supervisor.jsonl", c.next, 5);
  CHECK(c.text.empty());
  CHECK(c.next == 9);
  CHECK(c.at_end);
  // The line completed later is sent from there.
  write_file(tmp.path() / "supervisor.jsonl", "a\nbb\nccc\npartial line\n");
  c = read_output_chunk(tmp.path(), "supervisor.jsonl", 9, 64);
  CHECK(c.text == "partial line\n");
  CHECK(c.at_end);
}

TEST_CASE("run_index: a line longer than the bound is sent whole, and an absent file is at its end") {
  TempDir tmp("run-index-long");
  write_file(tmp.path() / "trajectory.csv", "t,x\n0,1234567890\n1,2\n");
  auto c = read_trajectory_chunk(tmp.path(), 4, 3);
  CHECK(c.text == "0,1234567890\n");
  CHECK_FALSE(c.at_end);
  c = read_trajectory_chunk(tmp.path(), c.next, 3);
  CHECK(c.text == "1,2\n");
  CHECK(c.at_end);
  c = read_output_chunk(tmp.path(), "agents/nobody.jsonl", 0, 16);
  CHECK(c.text.empty());
  CHECK(c.at_end);
}

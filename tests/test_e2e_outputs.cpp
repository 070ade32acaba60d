// The `outputs` key through the real CLI: the three levels, compressed run
// directories read back by replay, diff, plot, collect and pandas, the
// deduplicated cassette replayed byte for byte, and kill-and-resume with
// compression on.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdlib>
#include <random>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <zlib.h>
#include <zstd.h>

#include "arcmas/toolkit/cassette_format.hpp"
#include "codec/output_file.hpp"
#include "test_support.hpp"

using namespace arcmas::test;
namespace fs = std::filesystem;

namespace {

fs::path run_ok(const fs::path& out, const std::string& scen, const std::string& arch, const std::string& extra) {
  const auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario(scen).string(), scenario(arch).string(),
                                     out.string(), extra));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  return out;
}

std::vector<std::string> files_of(const fs::path& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).generic_string());
  std::sort(out.begin(), out.end());
  return out;
}

std::size_t lines_of(const std::string& text) { return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')); }

// The first Python that imports @p modules (python3, then Debian's), or "".
std::string python_with(const std::string& modules) {
  for (const char* python : {"python3", "/usr/bin/python3"})
    if (run_command(fmt::format("{} -c 'import {}' 2>/dev/null", python, modules)).exit_code == 0) return python;
  return "";
}

// How many gzip members or zstd frames @p file holds end to end; 0 if it
// does not decode whole.
int streams_in(const fs::path& file) {
  const std::string raw = read_file(file);
  int n = 0;
  std::size_t pos = 0;
  while (pos < raw.size()) {
    if (arcmas::compression_of(file) == arcmas::Compression::zstd) {
      const std::size_t size = ZSTD_findFrameCompressedSize(raw.data() + pos, raw.size() - pos);
      if (ZSTD_isError(size)) return 0;
      pos += size;
    } else {
      z_stream z{};
      inflateInit2(&z, 15 + 16);
      z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data() + pos));
      z.avail_in = static_cast<uInt>(raw.size() - pos);
      std::string sink(1 << 16, '\0');
      int rc = Z_OK;
      while (rc == Z_OK) {
        z.next_out = reinterpret_cast<Bytef*>(sink.data());
        z.avail_out = static_cast<uInt>(sink.size());
        rc = inflate(&z, Z_NO_FLUSH);
      }
      const bool ended = rc == Z_STREAM_END;
      pos = raw.size() - z.avail_in;
      inflateEnd(&z);
      if (!ended) return 0;
    }
    ++n;
  }
  return n;
}

// A killed run made from a complete one: the manifest back to "running",
// metrics.json gone, and every compressed file cut inside the end of its stream.
void make_killed(const fs::path& ref, const fs::path& out) {
  fs::copy(ref, out, fs::copy_options::recursive);
  fs::remove(out / "metrics.json");
  auto m = nlohmann::json::parse(read_file(out / "manifest.json"));
  m["status"] = "running";
  write_file(out / "manifest.json", m.dump(2));
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file() || arcmas::compression_of(e.path()) == arcmas::Compression::none) continue;
    const std::string raw = read_file(e.path());
    write_file(e.path(), raw.substr(0, raw.size() - std::min<std::size_t>(raw.size(), 7)));
  }
}

}  // namespace

TEST_CASE("outputs.level: full, decimated and metrics write what they say, with the same metrics") {
  TempDir tmp("outputs-levels");
  const std::string six_hours = "--set duration=6h";
  const auto full = run_ok(tmp.path() / "full", "case_iib", "arc", six_hours);
  const auto dec = run_ok(tmp.path() / "dec", "case_iib", "arc", six_hours + " --set outputs.level=decimated --set record_period=60");
  const auto met = run_ok(tmp.path() / "met", "case_iib", "arc", six_hours + " --set outputs.level=metrics");

  // full: the header and a row every 2 s sample from t = 0 (10 800 rows),
  // and the orchestrator's log.
  const std::string traj = read_file(full / "trajectory.csv");
  CHECK(lines_of(traj) == 1 + 6 * 1800);
  CHECK(fs::exists(full / "orchestrator.jsonl"));
  // decimated: every 30th of those rows, the event logs unchanged.
  const std::string dtraj = read_file(dec / "trajectory.csv");
  CHECK(lines_of(dtraj) == 1 + 6 * 60);
  const auto rows = parse_csv(traj), drows = parse_csv(dtraj);
  REQUIRE(drows.size() == 1 + 6 * 60);
  CHECK(drows[0] == rows[0]);
  CHECK(drows[1] == rows[1]);
  CHECK(drows[2] == rows[31]);
  CHECK(drows.back() == rows[1 + 359 * 30]);
  CHECK(read_file(dec / "orchestrator.jsonl") == read_file(full / "orchestrator.jsonl"));
  // metrics: the manifest and metrics.json only.
  CHECK(files_of(met) == std::vector<std::string>{"manifest.json", "metrics.json"});
  // The metrics do not depend on what is written.
  CHECK(read_file(dec / "metrics.json") == read_file(full / "metrics.json"));
  CHECK(read_file(met / "metrics.json") == read_file(full / "metrics.json"));
  CHECK(nlohmann::json::parse(read_file(met / "manifest.json")).at("status") == "complete");

  // Refused before the first sample, with a located line.
  auto r = run_cli(fmt::format("run {} {} --out {} -q --set outputs.level=decimated", scenario("case_iib").string(),
                               scenario("arc").string(), (tmp.path() / "bad1").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("outputs.level decimated needs a record_period longer than the sample period"));
  r = run_cli(fmt::format("run {} {} --out {} -q --set outputs.compression=bzip2", scenario("case_iib").string(),
                          scenario("arc").string(), (tmp.path() / "bad2").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("outputs"));
  CHECK_FALSE(fs::exists(tmp.path() / "bad1"));
  CHECK_FALSE(fs::exists(tmp.path() / "bad2"));
}

TEST_CASE("compressed run directories hold the plain run's outputs and are read by replay, diff, plot and pandas", "[slow]") {
  TempDir tmp("outputs-compressed");
  const std::string args = "--set duration=6h --seed 3";
  const auto plain = run_ok(tmp.path() / "plain", "case_iib", "rule_mas", args);
  for (const std::string codec : {"gzip", "zstd"}) {
    DYNAMIC_SECTION(codec) {
      const std::string suffix = codec == "gzip" ? ".gz" : ".zst";
      const auto packed = run_ok(tmp.path() / codec, "case_iib", "rule_mas", args + " --set outputs.compression=" + codec);
      CHECK(fs::exists(packed / ("trajectory.csv" + suffix)));
      CHECK(fs::exists(packed / ("orchestrator.jsonl" + suffix)));
      CHECK(fs::exists(packed / "agents" / ("tc_5.jsonl" + suffix)));
      CHECK(fs::exists(packed / "metrics.json"));  // small, and read by collect as it is
      CHECK_FALSE(fs::exists(packed / "trajectory.csv"));
      CHECK(fs::file_size(packed / ("trajectory.csv" + suffix)) * 3 < fs::file_size(plain / "trajectory.csv"));
      // The same outputs, decoded.
      CHECK(run_outputs(packed) == run_outputs(plain));
      // Each file one stream, which the codec's own command decodes too.
      for (const auto& f : files_of(packed)) {
        if (arcmas::compression_of(f) == arcmas::Compression::none) continue;
        INFO(f);
        CHECK(streams_in(packed / f) == 1);
      }
      if (run_command(codec + " --version >/dev/null 2>&1").exit_code == 0) {
        const auto r = run_command(fmt::format("{} -dc {} | cmp - {}", codec, (packed / ("trajectory.csv" + suffix)).string(),
                                               (plain / "trajectory.csv").string()));
        INFO(r.output);
        CHECK(r.exit_code == 0);
      }

      auto r = run_cli(fmt::format("replay {} --out {}", packed.string(), (tmp.path() / (codec + "-again")).string()));
      INFO(r.output);
      CHECK(r.exit_code == 0);
      CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));
      CHECK(fs::exists(tmp.path() / (codec + "-again") / ("trajectory.csv" + suffix)));

      // diff: only the outputs key of the inputs differs.
      r = run_cli(fmt::format("diff {} {} --json", plain.string(), packed.string()));
      INFO(r.output);
      const auto d = nlohmann::json::parse(r.output.substr(r.output.find('{')));
      CHECK(d.at("trajectory").is_null());
      CHECK_FALSE(d.contains("trajectory_note"));
      CHECK(d.at("agents").empty());
      REQUIRE(d.at("config_patch").size() == 1);
      CHECK(d.at("config_patch").at(0).at("path") == "/outputs");

      const std::string python = python_with_matplotlib();
      if (!python.empty()) {
        r = run_cli(fmt::format("plot {} -o {}", packed.string(), (tmp.path() / (codec + "-fig")).string()));
        INFO(r.output);
        CHECK(r.exit_code == 0);
        CHECK(fs::exists(tmp.path() / (codec + "-fig") / "overlay.png"));
      }

      // pandas reads the compressed trajectory directly (zstd needs its
      // zstandard module).
      const std::string module = codec == "gzip" ? "pandas" : "pandas, zstandard";
      const std::string py = python_with(module);
      if (py.empty()) {
        skip_test("no python3 imports " + module + " (Debian: python3-pandas, python3-zstandard)");
      } else {
        r = run_command(fmt::format(
            "{} -c 'import pandas as pd; a = pd.read_csv(\"{}\"); b = pd.read_csv(\"{}\"); "
            "print(len(a), len(a.columns), a.equals(b))'",
            py, (packed / ("trajectory.csv" + suffix)).string(), (plain / "trajectory.csv").string()));
        INFO(r.output);
        CHECK(r.exit_code == 0);
        CHECK_THAT(r.output, Catch::Contains(fmt::format("{} ", 6 * 1800)));
        CHECK_THAT(r.output, Catch::Contains(" True"));
      }
    }
  }
}

TEST_CASE("a campaign's outputs key applies to every run, and collect reads the compressed sweep") {
  TempDir tmp("outputs-campaign");
  const fs::path campaign = tmp.path() / "campaign.yaml";
  write_file(campaign, fmt::format("name: packed\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1, 2]\n"
                                   "set: [duration=600]\noutputs: {{level: full, compression: gzip}}\n",
                                   scenario("case_iib").string(), scenario("rule_mas").string()));
  const auto out = tmp.path() / "sweep";
  auto r = run_cli(fmt::format("sweep {} --out {} -j 2", campaign.string(), out.string()));
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  int runs = 0;
  for (const auto& e : fs::directory_iterator(out / "runs")) {
    if (!e.is_directory()) continue;
    CHECK(fs::exists(e.path() / "trajectory.csv.gz"));
    CHECK_FALSE(fs::exists(e.path() / "trajectory.csv"));
    ++runs;
  }
  CHECK(runs == 2);
  r = run_cli(fmt::format("collect {}", out.string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  const auto table = parse_csv(read_file(out / "runs.csv"));
  REQUIRE(table.size() == 3);
  CHECK(table[1][2] == "rule_mas");
  CHECK(table[1][4] == "complete");

  write_file(campaign, fmt::format("name: packed\nscenarios: [{}]\narchitectures: [{}]\nseeds: [1]\n"
                                   "outputs: {{compression: rar}}\n",
                                   scenario("case_iib").string(), scenario("rule_mas").string()));
  r = run_cli(fmt::format("sweep {} --out {}", campaign.string(), (tmp.path() / "bad").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("campaign.yaml:5"));
}

TEST_CASE("a deduplicated cassette stores each long message once and replays byte for byte") {
  TempDir tmp("outputs-cassette");
  const std::string args = "--set duration=2h --seed 5";
  const auto verbatim = run_ok(tmp.path() / "v1", "case_iib", "llm_mas_b", args);
  const auto dedup = run_ok(tmp.path() / "v2", "case_iib", "llm_mas_b", args + " --set outputs.cassette=deduplicated");
  const std::string v1 = read_file(verbatim / "llm" / "calls.jsonl"), v2 = read_file(dedup / "llm" / "calls.jsonl");
  CHECK(v2.size() * 2 < v1.size());
  // Everything but the cassette is the same.
  auto a = run_outputs(verbatim), b = run_outputs(dedup);
  a.erase("llm/calls.jsonl");
  b.erase("llm/calls.jsonl");
  CHECK(a == b);

  // Format 2: the header, then one line per call; expanded, every request
  // is the verbatim one and hashes as recorded.
  std::istringstream l1(v1), l2(v2);
  std::string line1, line2;
  REQUIRE(std::getline(l2, line2));
  CHECK(arcmas::cassette::header_format(nlohmann::json::parse(line2)) == 2);
  arcmas::cassette::MessageTable table;
  std::size_t calls = 0, referenced = 0;
  while (std::getline(l1, line1)) {
    REQUIRE(std::getline(l2, line2));
    auto j1 = nlohmann::json::parse(line1), j2 = nlohmann::json::parse(line2);
    referenced += line2.find("\"content_sha256\"") != std::string::npos;
    std::string missing;
    REQUIRE(table.expand(j2["request"], missing));
    CHECK(j2["request"] == j1["request"]);
    CHECK(arcmas::llm_request::request_hash_of(j2["request"]) == j2.at("request_hash").get<std::string>());
    ++calls;
  }
  CHECK_FALSE(std::getline(l2, line2));
  CHECK(calls > 100);
  CHECK(referenced + 6 >= calls);  // all but each agent's first call refer to its system prompt

  // replay of the deduplicated run, plain and compressed.
  auto r = run_cli(fmt::format("replay {} --out {}", dedup.string(), (tmp.path() / "v2-again").string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));
  CHECK(run_outputs(dedup, true) == run_outputs(tmp.path() / "v2-again", true));
  const auto packed = run_ok(tmp.path() / "v2z", "case_iib", "llm_mas_b",
                             args + " --set outputs.cassette=deduplicated --set outputs.compression=zstd");
  r = run_cli(fmt::format("replay {} --out {}", packed.string(), (tmp.path() / "v2z-again").string()));
  INFO(r.output);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.output, Catch::Contains("reproduced byte for byte"));

  // The replay backend given the deduplicated cassette directly answers a
  // fresh verbatim run as the live one was answered.
  const auto direct = run_ok(tmp.path() / "direct", "case_iib", "llm_mas_b",
                             args + fmt::format(" --set 'llm_backends.operator={{plugin: replay, cassette: {}}}'",
                                                (packed / "llm" / "calls.jsonl.zst").string()));
  a = run_outputs(verbatim, true);
  b = run_outputs(direct, true);
  CHECK(a == b);
}

TEST_CASE("resume with compression on: a torn stream end is cut, the file rewritten as one stream, and SIGKILLed runs finish byte for byte") {
  TempDir tmp("outputs-resume");
  // A killed compressed run made by hand: every file ends inside its stream.
  const auto ref = run_ok(tmp.path() / "ref", "case_iib", "llm_mas_b",
                          "--set duration=2h --set outputs.compression=gzip --set outputs.cassette=deduplicated");
  const auto torn = tmp.path() / "torn";
  make_killed(ref, torn);
  auto r = run_cli("resume " + torn.string());
  INFO(r.output);
  REQUIRE(r.exit_code == 0);
  CHECK(run_outputs(torn) == run_outputs(ref));
  const auto m = nlohmann::json::parse(read_file(torn / "manifest.json"));
  CHECK(m.at("resumes").at(0).at("torn_bytes_cut").at("trajectory.csv.gz").get<long>() > 0);
  CHECK(streams_in(torn / "trajectory.csv.gz") == 1);

  // Real kills of arc on mixed_4day with zstd.
  const std::vector<std::string> args = {"run", scenario("mixed_4day").string(), scenario("arc").string(), "-q",
                                         "--set", "outputs.compression=zstd"};
  const auto whole_ref = tmp.path() / "whole";
  const auto t0 = std::chrono::steady_clock::now();
  run_ok(whole_ref, "mixed_4day", "arc", "--set outputs.compression=zstd");
  const auto whole = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0);
  const auto expected = run_outputs(whole_ref);
  std::mt19937 rng(16);
  std::uniform_int_distribution<long> at(whole.count() / 10, whole.count() / 2);
  int resumed = 0;
  for (int i = 0; i < 6; ++i) {
    const auto out = tmp.path() / fmt::format("k{}", i);
    auto a = args;
    a.insert(a.begin() + 3, {"--out", out.string()});
    const int pid = spawn_cli(a);
    for (int k = 0; k < 2500 && !fs::exists(out / "trajectory.csv.zst"); ++k)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    const std::chrono::microseconds when(at(rng));
    const bool killed = kill_after(pid, when);
    if (!fs::exists(out / "manifest.json") || !killed ||
        nlohmann::json::parse(read_file(out / "manifest.json")).at("status") != "running") {
      WARN("kill " << i << " after " << when.count() << " us did not land in a running run");
      continue;
    }
    r = run_cli("resume " + out.string());
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
    CHECK(run_outputs(out) == expected);
    CHECK(streams_in(out / "trajectory.csv.zst") == 1);  // rewritten as one stream, then continued
    ++resumed;
    fs::remove_all(out);
  }
  WARN(resumed << " of 6 kills landed in a running run and were resumed");
  CHECK(resumed >= 4);
}

TEST_CASE("outputs.compression_level and outputs.significant_digits: validated, applied and labelled") {
  TempDir tmp("outputs-level-digits");
  const std::string args = "--set duration=6h";
  const auto plain = run_ok(tmp.path() / "plain", "case_iib", "arc", args);
  const auto fast = run_ok(tmp.path() / "z1", "case_iib", "arc", args + " --set outputs.compression=zstd");
  const auto slow = run_ok(tmp.path() / "z9", "case_iib", "arc",
                           args + " --set outputs.compression=zstd --set outputs.compression_level=9");
  CHECK(run_outputs(slow) == run_outputs(plain));
  CHECK(read_file(slow / "trajectory.csv.zst") != read_file(fast / "trajectory.csv.zst"));

  // Lossy, on request only: t exact, every other number within half a unit
  // of its 6th significant digit, the metrics those of the exact run, and
  // the manifest saying so.
  const auto lossy = run_ok(tmp.path() / "d6", "case_iib", "arc", args + " --set outputs.significant_digits=6");
  CHECK_FALSE(nlohmann::json::parse(read_file(plain / "manifest.json")).contains("lossy"));
  CHECK(nlohmann::json::parse(read_file(lossy / "manifest.json")).at("lossy").contains("trajectory.csv"));
  CHECK(read_file(lossy / "metrics.json") == read_file(plain / "metrics.json"));
  const auto exact = parse_csv(read_file(plain / "trajectory.csv")), rounded = parse_csv(read_file(lossy / "trajectory.csv"));
  REQUIRE(exact.size() == rounded.size());
  CHECK(rounded[0] == exact[0]);
  int numbers = 0, worse = 0;
  for (std::size_t r = 1; r < exact.size(); ++r) {
    CHECK(rounded[r][0] == exact[r][0]);
    for (std::size_t c = 1; c < exact[r].size(); ++c) {
      const std::string& cell = exact[r][c];
      char* end = nullptr;
      const double x = cell.empty() ? 0.0 : std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size()) {  // a winner's name, or empty
        CHECK(rounded[r][c] == cell);
        continue;
      }
      const double y = std::stod(rounded[r][c]);
      ++numbers;
      if (std::abs(x - y) > 5e-6 * std::abs(x) * (1 + 1e-9)) ++worse;
    }
  }
  CHECK(numbers > 10000);
  CHECK(worse == 0);
  CHECK(fs::file_size(lossy / "trajectory.csv") < fs::file_size(plain / "trajectory.csv"));

  // Bad values end before the first sample with a located line.
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"--set outputs.compression_level=3", "a compression level needs outputs.compression gzip or zstd"},
      {"--set outputs.compression=gzip --set outputs.compression_level=12", "expected an integer from 1 to 9 for gzip"},
      {"--set outputs.compression=zstd --set outputs.compression_level=0", "compression_level"},
      {"--set outputs.significant_digits=0", "significant_digits"},
      {"--set outputs.significant_digits=2.5", "significant_digits"}};
  int k = 0;
  for (const auto& [flags, message] : bad) {
    const auto out = tmp.path() / fmt::format("bad{}", k++);
    const auto r = run_cli(fmt::format("run {} {} --out {} -q {}", scenario("case_iib").string(), scenario("arc").string(),
                                       out.string(), flags));
    INFO(flags << "\n"
               << r.output);
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.output, Catch::Contains(message));
    CHECK_THAT(r.output, Catch::Contains("outputs"));
    CHECK_FALSE(fs::exists(out));
  }
}

TEST_CASE("outputs.cassette none: a metrics-level LLM run without its cassette, refused by replay and resume") {
  TempDir tmp("outputs-no-cassette");
  const std::string args = "--set duration=1h --set outputs.level=metrics";
  const auto kept = run_ok(tmp.path() / "kept", "case_iib", "llm_mas_b", args);
  const auto bare = run_ok(tmp.path() / "bare", "case_iib", "llm_mas_b", args + " --set outputs.cassette=none");
  CHECK(files_of(kept) == std::vector<std::string>{"llm/calls.jsonl", "manifest.json", "metrics.json"});
  CHECK(files_of(bare) == std::vector<std::string>{"manifest.json", "metrics.json"});
  CHECK(read_file(bare / "metrics.json") == read_file(kept / "metrics.json"));

  auto r = run_cli(fmt::format("replay {} --out {}", bare.string(), (tmp.path() / "again").string()));
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("recorded no calls"));

  const auto killed = tmp.path() / "killed";
  make_killed(bare, killed);
  r = run_cli("resume " + killed.string());
  INFO(r.output);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("outputs.cassette: the run kept no cassette"));
  CHECK_FALSE(fs::exists(killed / "metrics.json"));

  // Only at the metrics level: the others keep what replay and resume read.
  r = run_cli(fmt::format("run {} {} --out {} -q --set outputs.cassette=none", scenario("case_iib").string(),
                          scenario("llm_mas_b").string(), (tmp.path() / "bad").string()));
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Contains("cassette none is only for outputs.level metrics"));
  CHECK_FALSE(fs::exists(tmp.path() / "bad"));
}

TEST_CASE("trajectory.csv: a schedule named with a comma and quotes is one quoted column, read back by diff") {
  TempDir tmp("e2e-outputs-csv-names");
  // A schedule is named by its YAML key, which may hold anything.
  std::string text = read_file(scenario("case_iib"));
  const std::string at = "  u0: 50 ";
  REQUIRE(text.find(at) != std::string::npos);
  text.insert(text.find(at), "  'a,b \"q\"': 1\n");
  write_file(tmp.path() / "s.yaml", text);
  for (const char* run : {"a", "b"}) {
    const auto r = run_cli(fmt::format("run {} {} --out {} -q --set duration=600", (tmp.path() / "s.yaml").string(),
                                       scenario("arc").string(), (tmp.path() / run).string()));
    INFO(r.output);
    REQUIRE(r.exit_code == 0);
  }
  const auto rows = read_csv(tmp.path() / "a" / "trajectory.csv");
  REQUIRE(rows.size() > 2);
  const auto& header = rows[0];
  const auto it = std::find(header.begin(), header.end(), "a,b \"q\"");
  REQUIRE(it != header.end());
  CHECK(rows[1].size() == header.size());
  CHECK(rows[1][static_cast<std::size_t>(it - header.begin())] == "1");
  CHECK_THAT(read_file(tmp.path() / "a" / "trajectory.csv"), Catch::Contains(",\"a,b \"\"q\"\"\","));
  const auto d = run_cli(fmt::format("diff {} {}", (tmp.path() / "a").string(), (tmp.path() / "b").string()));
  INFO(d.output);
  CHECK(d.exit_code == 0);
  CHECK_THAT(d.output, Catch::Contains("identical: same inputs, trajectories"));
}

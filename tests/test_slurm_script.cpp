// The Slurm array script and the GNU parallel line `sweep --emit-slurm`
// writes, and the shell quoting of the paths in them.
#include <catch2/catch.hpp>

#include "base/errors.hpp"
#include "campaign/slurm_script.hpp"

using namespace arcmas;

TEST_CASE("slurm script: an array of N tasks, task K running slice K of N, paths quoted for the shell") {
  CHECK(shell_quote("/a/b-c_d.yaml") == "/a/b-c_d.yaml");
  CHECK(shell_quote("/a b/it's") == "'/a b/it'\\''s'");
  CHECK(shell_quote("") == "''");
  SlurmOptions o;
  o.executable = "/opt/arcmas/bin/arcmas";
  o.campaign = "/home/u/my campaign.yaml";
  o.out = "/scratch/out";
  o.tasks = 12;
  o.jobs_per_task = 2;
  o.name = "c1";
  const std::string s = slurm_script(o);
  CHECK_THAT(s, Catch::StartsWith("#!/bin/bash\n"));
  CHECK_THAT(s, Catch::Contains("#SBATCH --job-name=c1\n#SBATCH --array=1-12\n"));
  CHECK_THAT(s, Catch::Contains("#SBATCH --cpus-per-task=2\n"));
  CHECK_THAT(s, Catch::Contains("#SBATCH --output=/scratch/out/slurm/task-%a.out\n"));
  CHECK(s.find("--partition") == std::string::npos);
  CHECK(s.find("--time") == std::string::npos);
  CHECK_THAT(s, Catch::EndsWith("exec /opt/arcmas/bin/arcmas -q sweep '/home/u/my campaign.yaml' --out /scratch/out "
                                "--jobs 2 --shard \"$SLURM_ARRAY_TASK_ID\"/12\n"));
  o.partition = "short";
  o.time = "00:30:00";
  o.array_max = 4;
  const std::string t = slurm_script(o);
  CHECK_THAT(t, Catch::Contains("#SBATCH --array=1-12%4\n"));
  CHECK_THAT(t, Catch::Contains("#SBATCH --partition=short\n#SBATCH --time=00:30:00\n"));
  CHECK(parallel_line(o) ==
        "seq 1 12 | arcmas_bin=/opt/arcmas/bin/arcmas arcmas_campaign='/home/u/my campaign.yaml' "
        "arcmas_out=/scratch/out parallel --jobs \"$(nproc)\" "
        "'\"$arcmas_bin\" -q sweep \"$arcmas_campaign\" --out \"$arcmas_out\" --jobs 2 --shard {}/12'\n");
}

TEST_CASE("slurm script: a value of an #SBATCH line is one sbatch word, and % in a path is literal") {
  CHECK(sbatch_quote("c1") == "c1");
  CHECK(sbatch_quote("/a b") == "\"/a b\"");
  CHECK(sbatch_quote("it's \"x\" #1 \\") == "\"it's \\\"x\\\" \\#1 \\\\\"");
  CHECK(sbatch_pattern_literal("/a%b/%%") == "/a%%b/%%%%");
  SlurmOptions o;
  o.executable = "/opt/arcmas/bin/arcmas";
  o.campaign = "/c.yaml";
  o.out = "/scratch/50% done/it's #1";
  o.tasks = 2;
  o.name = "c1";
  const std::string s = slurm_script(o);
  CHECK_THAT(s, Catch::Contains("\n#SBATCH --output=\"/scratch/50%% done/it's \\#1/slurm/task-%a.out\"\n"));
  CHECK_THAT(s, Catch::Contains("--out '/scratch/50% done/it'\\''s #1' --jobs 1"));
  CHECK_THAT(s, Catch::Contains("# Afterwards: /opt/arcmas/bin/arcmas collect '/scratch/50% done/it'\\''s #1'\n"));
}

TEST_CASE("slurm script: a path with a newline or another control character is refused, naming the option") {
  SlurmOptions o;
  o.executable = "/opt/arcmas/bin/arcmas";
  o.campaign = "/c.yaml";
  o.tasks = 2;
  o.name = "c1";
  // A newline would end the comment or #SBATCH line it is on; what follows
  // would be a command of the batch script.
  o.out = "/tmp/x\necho injected #";
  REQUIRE_THROWS_WITH(slurm_script(o), "--out: '/tmp/x\\x0aecho injected #' holds a newline (\\x0a); a path written "
                                       "into slurm/sweep.sbatch and slurm/parallel.sh may hold no control character");
  REQUIRE_THROWS_AS(parallel_line(o), ConfigError);
  o.out = "/tmp/x\ry";
  REQUIRE_THROWS_WITH(check_script_paths(o), Catch::Contains("holds a carriage return (\\x0d)"));
  o.out = "/tmp/x\x1b[2Jy";
  REQUIRE_THROWS_WITH(check_script_paths(o), Catch::Contains("holds the control character \\x1b"));
  o.out = "/tmp/x\xc2\x85y";  // U+0085, NEXT LINE
  REQUIRE_THROWS_WITH(check_script_paths(o), "--out: '/tmp/x\\u0085y' holds the control character U+0085; a path "
                                             "written into slurm/sweep.sbatch and slurm/parallel.sh may hold no "
                                             "control character");
  o.out = "/tmp/\xc3\xa9t\xc3\xa9";  // é: not a control character
  CHECK_NOTHROW(check_script_paths(o));
  o.out = "/tmp/a\\b";
  REQUIRE_THROWS_WITH(check_script_paths(o), Catch::StartsWith("--out: '/tmp/a\\b' holds a backslash"));
  o.out = "/tmp/ok";
  o.campaign = "/c\t.yaml";
  REQUIRE_THROWS_WITH(check_script_paths(o), Catch::StartsWith("campaign: '/c\\x09.yaml' holds the control"));
}

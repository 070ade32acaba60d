// The Slurm array script and the GNU parallel line `sweep --emit-slurm`
// writes, and the shell quoting of the paths in them.
#include <catch2/catch.hpp>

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
        "seq 1 12 | parallel --jobs \"$(nproc)\" /opt/arcmas/bin/arcmas -q sweep "
        "'/home/u/my campaign.yaml' --out /scratch/out --jobs 2 --shard {}/12\n");
}

// autogyro export --csv / --series / --json: the files' content against the database (a tiny job
// flown by the real worker, and a campaign written through the store), and the refusals that name
// the job and what it has.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sqlite3.h>

#include "storage/results_store.h"
#include "tests/support/csv.h"
#include "tests/support/worker_test_support.h"

namespace autogyro::jobs {
namespace {

using namespace testing_support;
using test_support::parse_csv;

// A results file with one tiny job of two 20 s runs (series every 5 s), flown once per process.
const std::string& flown_database() {
  static const std::string db = [] {
    // Per process: CTest runs each test in its own process, in parallel.
    const std::string dir = fresh_directory(fmt::format("export-flown-{}", ::getpid()));
    write_text(dir + "/tiny.toml", tiny_spec(2, 20.0));
    const CliOutcome run = cli({"run", dir + "/tiny.toml", "--db", dir + "/R.db", "--threads", "1"});
    EXPECT_EQ(run.exit_code, 0) << run.out << run.err;
    return dir + "/R.db";
  }();
  return db;
}

// The column index of `name` in a CSV header (fails the test when absent).
std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  const auto found = std::find(header.begin(), header.end(), name);
  EXPECT_NE(found, header.end()) << name;
  return static_cast<std::size_t>(found - header.begin());
}

TEST(Export, SeriesCsvHoldsEveryStoredSampleInLongFormatWithCurrentNames) {
  const std::string db = flown_database();
  const std::string out = fresh_directory("export-series") + "/series.csv";
  const CliOutcome exported = cli({"export", "1", "--db", db, "--series", out});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const auto rows = parse_csv(read_text(out));
  ASSERT_GT(rows.size(), 1u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"job", "run", "series", "unit", "time_s", "value"}));

  storage::ResultsReader reader(db);
  std::size_t row = 1, samples = 0;
  for (std::int64_t run = 0; run < 2; ++run) {
    const std::vector<std::string> channels = reader.series_channels(1, run);
    ASSERT_FALSE(channels.empty());
    for (const std::string& channel : channels) {
      EXPECT_EQ(channel.find("_mps"), std::string::npos) << channel;
      EXPECT_FALSE(channel.ends_with("_nm")) << channel;
      const std::optional<storage::SeriesRecord> series = reader.series(1, run, channel);
      ASSERT_TRUE(series.has_value());
      for (std::size_t k = 0; k < series->samples.size(); ++k, ++row, ++samples) {
        ASSERT_LT(row, rows.size());
        const std::vector<std::string>& r = rows[row];
        ASSERT_EQ(r.size(), 6u);
        EXPECT_EQ(r[0], "1");
        EXPECT_EQ(r[1], std::to_string(run));
        EXPECT_EQ(r[2], channel);
        EXPECT_EQ(r[3], series->unit);
        EXPECT_EQ(std::stod(r[4]), series->t0_s + static_cast<double>(k) * series->dt_s);
        if (std::isnan(series->samples[k])) {
          EXPECT_EQ(r[5], "");
        } else {
          EXPECT_EQ(std::stod(r[5]), series->samples[k]) << channel << " sample " << k;  // shortest round trip: exact
        }
      }
    }
  }
  EXPECT_EQ(row, rows.size());
  EXPECT_NE(exported.out.find(fmt::format("wrote {} series samples of job 1", samples)), std::string::npos) << exported.out;
}

TEST(Export, SeriesOfOneRunAndChannelAndRefusalsNameWhatTheJobHas) {
  const std::string db = flown_database();
  const std::string dir = fresh_directory("export-series-select");
  const CliOutcome one = cli({"export", "1", "--db", db, "--series", dir + "/z.csv", "--run", "1", "--channel", "z_m"});
  ASSERT_EQ(one.exit_code, 0) << one.err;
  const auto rows = parse_csv(read_text(dir + "/z.csv"));
  storage::ResultsReader reader(db);
  ASSERT_EQ(rows.size(), 1 + reader.series(1, 1, "z_m")->samples.size());
  for (std::size_t k = 1; k < rows.size(); ++k) {
    EXPECT_EQ(rows[k][1], "1");
    EXPECT_EQ(rows[k][2], "z_m");
  }

  const CliOutcome run = cli({"export", "1", "--db", db, "--series", dir + "/x.csv", "--run", "7"});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("--run 7: job 1 has runs 0..1"), std::string::npos) << run.err;
  const CliOutcome channel = cli({"export", "1", "--db", db, "--series", dir + "/x.csv", "--channel", "wind_mps_typo"});
  EXPECT_EQ(channel.exit_code, 2);
  EXPECT_NE(channel.err.find("no such series in job 1; it has: "), std::string::npos) << channel.err;
  EXPECT_NE(channel.err.find("wind_m_s"), std::string::npos) << channel.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.csv"));
  const CliOutcome alone = cli({"export", "1", "--db", db, "--run", "0"});
  EXPECT_EQ(alone.exit_code, 2);
  EXPECT_NE(alone.err.find("nothing to write"), std::string::npos) << alone.err;
}

TEST(Export, JsonHoldsRunsWithParametersMetricsAndStatusExactly) {
  const std::string db = flown_database();
  const std::string out = fresh_directory("export-json") + "/job.json";
  const CliOutcome exported = cli({"export", "1", "--db", db, "--json", out});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const nlohmann::json document = nlohmann::json::parse(read_text(out));
  storage::ResultsReader reader(db);
  EXPECT_EQ(document["job"]["id"], 1);
  EXPECT_EQ(document["job"]["name"], "tiny");
  EXPECT_EQ(document["job"]["kind"], "batch");
  EXPECT_EQ(document["job"]["spec_text"], reader.job(1)->spec_text);
  const std::vector<storage::RunRecord> runs = reader.runs(1);
  const storage::MetricTable metrics = reader.metrics(1);
  ASSERT_EQ(document["runs"].size(), runs.size());
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const nlohmann::json& run = document["runs"][k];
    EXPECT_EQ(run["run_index"], runs[k].run_index);
    EXPECT_EQ(run["seed"].get<std::uint64_t>(), runs[k].seed);
    EXPECT_EQ(run["status"], std::string(storage::to_string(runs[k].status)));
    EXPECT_EQ(run["parameters"], nlohmann::json::parse(runs[k].parameters_json));
    EXPECT_TRUE(run["parameters"].contains("controller.adaptive.k1")) << run["parameters"].dump();
    const auto& stored = metrics.at(runs[k].run_index);
    ASSERT_EQ(run["metrics"].size(), stored.size());
    for (const auto& [name, value] : stored) {
      if (value) {
        EXPECT_EQ(run["metrics"][name].get<double>(), *value) << name;
      } else {
        EXPECT_TRUE(run["metrics"][name].is_null()) << name;
      }
    }
  }
}

TEST(Export, RunsCsvKeepsItsColumnsAndAFailedRunItsReason) {
  const std::string db = flown_database();
  const std::string out = fresh_directory("export-csv") + "/runs.csv";
  ASSERT_EQ(cli({"export", "1", "--db", db, "--csv", out}).exit_code, 0);
  const auto rows = parse_csv(read_text(out));
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(std::vector<std::string>(rows[0].begin(), rows[0].begin() + 4),
            (std::vector<std::string>{"run_index", "seed", "status", "failure_reason"}));
  storage::ResultsReader reader(db);
  const std::size_t tension = column(rows[0], "tension_max_n");
  const auto values = reader.metric_values(1, "tension_max_n");
  ASSERT_EQ(values.size(), 2u);
  for (std::size_t run = 0; run < 2; ++run) {
    ASSERT_TRUE(values[run].second.has_value());
    EXPECT_EQ(std::stod(rows[run + 1][tension]), *values[run].second);
  }
}

// A file written before issue 14's renames holds wind_mps, mean_wind_mps, u_1_nm, u_2_nm: replay
// compares every series of the rerun against them, and export writes them under the new names.
TEST(Export, AFileWithLegacySeriesNamesReplaysAndExportsUnderTheCurrentNames) {
  const std::string dir = fresh_directory("export-legacy");
  const std::string db = dir + "/old.db";
  std::filesystem::copy_file(flown_database(), db);
  sqlite3* connection = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &connection), SQLITE_OK);
  const char* rename =
      "UPDATE series SET channel = CASE channel WHEN 'wind_m_s' THEN 'wind_mps' WHEN 'mean_wind_m_s' THEN 'mean_wind_mps' "
      "WHEN 'u_1_n_m' THEN 'u_1_nm' WHEN 'u_2_n_m' THEN 'u_2_nm' END "
      "WHERE channel IN ('wind_m_s', 'mean_wind_m_s', 'u_1_n_m', 'u_2_n_m')";
  ASSERT_EQ(sqlite3_exec(connection, rename, nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_changes(connection), 8);  // 4 channels x 2 runs
  sqlite3_close(connection);

  std::size_t channels = 0;
  {
    storage::ResultsReader reader(db);
    channels = reader.series_channels(1, 0).size();
  }
  const CliOutcome replay = cli({"replay", "1", "0", "--db", db, "--out", dir + "/replay"});
  EXPECT_EQ(replay.exit_code, 0) << replay.out << replay.err;
  EXPECT_NE(replay.out.find(fmt::format("{} series compared: reproduced exactly", channels)), std::string::npos) << replay.out;

  ASSERT_EQ(cli({"export", "1", "--db", db, "--series", dir + "/old.csv"}).exit_code, 0);
  ASSERT_EQ(cli({"export", "1", "--db", flown_database(), "--series", dir + "/new.csv"}).exit_code, 0);
  EXPECT_EQ(read_text(dir + "/old.csv"), read_text(dir + "/new.csv"));
}

// A campaign of three evaluations (two training stages, one validation) written through the store.
std::string campaign_database(const std::string& dir) {
  const std::string db = dir + "/C.db";
  storage::ResultsStore store(db);
  storage::JobRecord job;
  job.name = "tune k";
  job.spec_text = "[campaign]\nname = \"tune k\"\n";
  job.spec_hash = "abc";
  const std::int64_t id = store.create_campaign(job);
  auto record = [&](std::int64_t stage, const std::string& key, const std::string& set, double k1, double objective, bool feasible,
                    const std::string& status) {
    storage::CampaignEvaluationRecord e;
    e.job_id = id;
    e.stage = stage;
    e.point_key = key;
    e.gains_json = fmt::format(R"({{"k1": {}, "k3": 0.01}})", k1);
    e.seed_set = set;
    e.seed_count = 2;
    e.objective = objective;
    e.feasible = feasible;
    e.status = status;
    e.failure_count = status == "failures" ? 1 : 0;
    e.message = status == "failures" ? "run 1: tether went slack, at t = 3 s" : "";
    e.wall_time_s = 1.25;
    e.constraints = {{"tension_max_n p95", 1234.5 + k1, 1400.0}, {"failure_rate", feasible ? 0.0 : 0.5, 0.25}};
    e.runs = {{0, 11, false, "", R"({"tension_max_n": 1200.25})", 0.5}, {1, 12, !feasible, feasible ? "" : "slack", "", 0.75}};
    store.store_evaluation(e);
  };
  record(0, "a", "training[0:2]", -0.0003, 0.1 + 0.2, true, "ok");
  record(1, "b", "training[0:4]", -0.0001, 2.5, false, "failures");
  record(2, "a", "validation[0:2]", -0.0003, 0.75, true, "ok");
  return db;
}

// Issue 27: in the training stages a constraint is met against its limit less the in-sample
// margin, as the optimiser and the campaign's page judge it, not against the plain limit.
TEST(Export, ACampaignsConstraintsAreJudgedAgainstTheLimitsThatWereApplied) {
  const std::string dir = fresh_directory("export-applied-limits");
  const std::string db = dir + "/C.db";
  {
    storage::ResultsStore store(db);
    storage::JobRecord job;
    job.name = "applied";
    job.spec_text =
        "[campaign]\nname = \"applied\"\nmax_evaluations = 4\nstages = [2]\nvalidation_seeds = 2\n"
        "[scenario]\nduration_s = 600\n[[variable]]\nkey = \"kp2\"\nlower = 20\nupper = 400\n"
        "[[constraint]]\nmetric = \"tension_max_n\"\nstatistic = \"p95\"\nlimit = 1350.0\nin_sample_margin = 0.01\n";
    job.spec_hash = "applied";
    const std::int64_t id = store.create_campaign(job);
    for (const auto& [stage, set] : {std::pair<std::int64_t, const char*>{0, "training[0:2]"}, {1, "validation[0:2]"}}) {
      storage::CampaignEvaluationRecord e;
      e.job_id = id;
      e.stage = stage;
      e.point_key = set;
      e.gains_json = R"({"kp2": 100})";
      e.seed_set = set;
      e.seed_count = 2;
      e.objective = 1.0;
      e.status = "ok";
      e.constraints = {{"tension_max_n p95", 1340.0, 1350.0}};
      store.store_evaluation(e);
    }
  }
  const CliOutcome exported = cli({"export", "1", "--db", db, "--csv", dir + "/e.csv", "--json", dir + "/e.json"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const auto rows = parse_csv(read_text(dir + "/e.csv"));
  ASSERT_EQ(rows.size(), 3u);
  const auto& h = rows[0];
  EXPECT_EQ(std::stod(rows[1][column(h, "tension_max_n p95 applied limit")]), 1336.5);
  EXPECT_EQ(rows[1][column(h, "tension_max_n p95 met")], "0") << "1340 N is above the in-sample limit 1336.5 N";
  EXPECT_EQ(std::stod(rows[2][column(h, "tension_max_n p95 applied limit")]), 1350.0);
  EXPECT_EQ(rows[2][column(h, "tension_max_n p95 met")], "1") << "out of sample the plain limit applies";
  const nlohmann::json document = nlohmann::json::parse(read_text(dir + "/e.json"));
  EXPECT_FALSE(document["evaluations"][0]["constraints"][0]["met"].get<bool>());
  EXPECT_EQ(document["evaluations"][0]["constraints"][0]["applied_limit"].get<double>(), 1336.5);
  EXPECT_TRUE(document["evaluations"][1]["constraints"][0]["met"].get<bool>());
}

TEST(Export, ACampaignWritesItsEvaluationsNotZeroRuns) {
  const std::string dir = fresh_directory("export-campaign");
  const std::string db = campaign_database(dir);
  const CliOutcome exported = cli({"export", "1", "--db", db, "--csv", dir + "/e.csv", "--json", dir + "/e.json"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_NE(exported.out.find("wrote 3 evaluations x (2 gains, 2 constraints) of campaign 1"), std::string::npos) << exported.out;
  const auto rows = parse_csv(read_text(dir + "/e.csv"));
  ASSERT_EQ(rows.size(), 4u);
  const auto& h = rows[0];
  EXPECT_EQ(rows[1][column(h, "sample")], "in");
  EXPECT_EQ(rows[3][column(h, "sample")], "out");
  EXPECT_EQ(rows[3][column(h, "seed_set")], "validation[0:2]");
  EXPECT_EQ(std::stod(rows[1][column(h, "objective")]), 0.1 + 0.2);  // shortest round trip: exact
  EXPECT_EQ(std::stod(rows[2][column(h, "k1")]), -0.0001);
  EXPECT_EQ(rows[2][column(h, "feasible")], "0");
  EXPECT_EQ(rows[2][column(h, "status")], "failures");
  EXPECT_EQ(rows[2][column(h, "message")], "run 1: tether went slack, at t = 3 s");  // quoted, read back whole
  EXPECT_EQ(std::stod(rows[2][column(h, "tension_max_n p95")]), 1234.5 - 0.0001);
  EXPECT_EQ(std::stod(rows[2][column(h, "tension_max_n p95 limit")]), 1400.0);
  EXPECT_EQ(std::stod(rows[2][column(h, "failure_rate")]), 0.5);

  const nlohmann::json document = nlohmann::json::parse(read_text(dir + "/e.json"));
  EXPECT_EQ(document["job"]["kind"], "campaign");
  ASSERT_EQ(document["evaluations"].size(), 3u);
  const nlohmann::json& second = document["evaluations"][1];
  EXPECT_EQ(second["gains"]["k1"].get<double>(), -0.0001);
  EXPECT_EQ(second["sample"], "in");
  EXPECT_FALSE(second["feasible"].get<bool>());
  EXPECT_FALSE(second["constraints"][1]["met"].get<bool>());
  ASSERT_EQ(second["runs"].size(), 2u);
  EXPECT_EQ(second["runs"][1]["status"], "failed");
  EXPECT_EQ(second["runs"][0]["metrics"]["tension_max_n"].get<double>(), 1200.25);

  const CliOutcome series = cli({"export", "1", "--db", db, "--series", dir + "/s.csv"});
  EXPECT_EQ(series.exit_code, 2);
  EXPECT_NE(series.err.find("job 1 'tune k' is a tuning campaign"), std::string::npos) << series.err;
  EXPECT_NE(series.err.find("--csv FILE or --json FILE"), std::string::npos) << series.err;
}

TEST(Export, AnUnknownJobIsNamedWithTheJobsTheFileHolds) {
  const std::string dir = fresh_directory("export-unknown");
  const std::string db = campaign_database(dir);
  const CliOutcome exported = cli({"export", "4", "--db", db, "--json", dir + "/x.json"});
  EXPECT_EQ(exported.exit_code, 2);
  EXPECT_NE(exported.err.find("no job 4 in '" + db + "' (it holds job 1 'tune k' (campaign))"), std::string::npos) << exported.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.json"));
}

}  // namespace
}  // namespace autogyro::jobs

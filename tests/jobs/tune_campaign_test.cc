// Tuning campaigns on a fake, instantaneous simulator (an analytic function of the gains plus
// seed noise): the whole machinery - spec, common random numbers, stages, constraints, storage,
// resume, threads, failures - in milliseconds. The real model is tested in tune_campaign_long_test.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "core/turbulent_wind.h"
#include "jobs/campaign_spec.h"
#include "jobs/tune_campaign.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

using batch::FlightOutcome;
using batch::FlightSimulator;

namespace fs = std::filesystem;

// k1 in [-0.003, 0.001], k2 in [-0.01, 0], k3 in [0.005, 0.05] (log). The deficit's unconstrained
// minimum is at (-0.001, -0.004, 0.03); tension grows with k3, so P95 tension <= 1200 N holds for
// k3 below about 0.019: the constrained optimum sits on the constraint.
struct FakeSpec {
  std::string algorithm = "LN_COBYLA";
  std::string max_evaluations = "[30, 12]";
  std::string stages = "[3, 6]";
  int validation_seeds = 6;
  std::string extra;  // more [campaign] keys
  std::string k1_initial, k2_initial, k3_initial;
  std::string k3_lower = "0.005";
  std::string tension_limit = "1200.0";
  std::string tension_margin = "0.02";

  std::string text() const {
    auto initial = [](const std::string& value) { return value.empty() ? std::string() : "initial = " + value + "\n"; };
    return "[campaign]\nname = \"fake\"\nseed = 11\nalgorithm = \"" + algorithm + "\"\nmax_evaluations = " + max_evaluations +
           "\nstages = " + stages + "\nvalidation_seeds = " + std::to_string(validation_seeds) + "\ninitial_step = 0.2\n" + extra +
           "\n[scenario]\nname = \"never flown\"\n"
           "\n[[variable]]\nkey = \"k1\"\nlower = -0.003\nupper = 0.001\n" + initial(k1_initial) +
           "\n[[variable]]\nkey = \"k2\"\nlower = -0.01\nupper = 0.0\n" + initial(k2_initial) +
           "\n[[variable]]\nkey = \"k3\"\nlower = " + k3_lower + "\nupper = 0.05\nscale = \"log\"\n" + initial(k3_initial) +
           "\n[[constraint]]\nmetric = \"tension_max_n\"\nstatistic = \"p95\"\nlimit = " + tension_limit +
           "\nin_sample_margin = " + tension_margin + "\n\n[[constraint]]\nmetric = \"failure_rate\"\nlimit = 0.34\n";
  }
  CampaignSpec parse() const { return parse_campaign_spec(text(), "fake.toml"); }
};

double seed_noise(const core::ClosedLoopScenario& scenario) {
  core::PortableRandom random(scenario.wind.turbulence.seed);
  return random.uniform();
}

FlightOutcome fake_flight(const core::ClosedLoopScenario& scenario) {
  const core::AdaptiveGains& k = scenario.supervisor.adaptive;
  const double u = seed_noise(scenario);
  FlightOutcome flight;
  flight.completed = true;
  flight.metrics["altitude_deficit_mean_m"] = 2 + std::pow((k.k1 + 0.001) / 0.001, 2) + std::pow((k.k2 + 0.004) / 0.004, 2) +
                                              std::pow((k.k3 - 0.03) / 0.01, 2) + 0.5 * u;
  flight.metrics["tension_max_n"] = 1000 + 8000 * k.k3 + 50 * u;
  flight.wall_time_s = 1e-3;
  return flight;
}

// The fake with trouble, more often the further the gains go: the simulation throws when the
// seed's noise u is below (k2 + 0.001) / 0.001 (k2 above -0.001), the flight does not complete
// when u is below (k1 - 0.0002) / 0.0006 (k1 above 0.0002), and the deficit is NaN for k3 > 0.045.
FlightOutcome troubled_flight(const core::ClosedLoopScenario& scenario) {
  const core::AdaptiveGains& k = scenario.supervisor.adaptive;
  const double u = seed_noise(scenario);
  if (u < (k.k2 + 0.001) / 0.001) throw std::runtime_error("simulated blow-up");
  FlightOutcome flight = fake_flight(scenario);
  if (u < (k.k1 - 0.0002) / 0.0006) {
    flight.completed = false;
    flight.failed = true;
    flight.failure_reason = "ground strike at 12 s";
  }
  if (k.k3 > 0.045) flight.metrics["altitude_deficit_mean_m"] = std::numeric_limits<double>::quiet_NaN();
  return flight;
}

struct TemporaryDatabase {
  fs::path path;
  explicit TemporaryDatabase(const std::string& name)
      : path(fs::temp_directory_path() / ("autogyro-tune-test-" + std::to_string(::getpid()) + "-" + name)) {
    remove();
  }
  ~TemporaryDatabase() { remove(); }
  void remove() const {
    for (const std::string suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
  }
  std::string str() const { return path.string(); }
};

// Records every (point, seed) the simulator is asked for.
struct CountingSimulator {
  std::mutex mutex;
  std::multiset<std::string> calls;
  FlightSimulator wrap(FlightSimulator inner) {
    return [this, inner](const core::ClosedLoopScenario& scenario) {
      const core::AdaptiveGains& k = scenario.supervisor.adaptive;
      char key[160];
      std::snprintf(key, sizeof key, "%a %a %a %llu", k.k1, k.k2, k.k3,
                    static_cast<unsigned long long>(scenario.wind.turbulence.seed));
      {
        const std::lock_guard lock(mutex);
        calls.insert(key);
      }
      return inner(scenario);
    };
  }
};

optimize::CampaignOptions fake_options(int threads = 2) {
  optimize::CampaignOptions options;
  options.threads = threads;
  options.simulator = fake_flight;
  return options;
}

void expect_same_evaluation(const optimize::PointEvaluation& a, const optimize::PointEvaluation& b) {
  EXPECT_EQ(a.point, b.point);
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_EQ(a.constraint_values, b.constraint_values);
  EXPECT_EQ(a.objective_samples, b.objective_samples);
  EXPECT_EQ(a.seeds, b.seeds);
}

void expect_same_result(const optimize::CampaignSummary& a, const optimize::CampaignSummary& b) {
  ASSERT_EQ(a.status, optimize::CampaignStatus::kCompleted);
  ASSERT_EQ(b.status, optimize::CampaignStatus::kCompleted);
  expect_same_evaluation(a.best_in_sample, b.best_in_sample);
  expect_same_evaluation(a.reference_in_sample, b.reference_in_sample);
  expect_same_evaluation(a.best_validation, b.best_validation);
  expect_same_evaluation(a.reference_validation, b.reference_validation);
  EXPECT_EQ(a.evaluations_asked, b.evaluations_asked);
  ASSERT_EQ(a.stages.size(), b.stages.size());
  for (std::size_t s = 0; s < a.stages.size(); ++s) {
    EXPECT_EQ(a.stages[s].terminations, b.stages[s].terminations);
    EXPECT_EQ(a.stages[s].evaluations, b.stages[s].evaluations);
  }
}

// The stored evaluations of a campaign: (stage, gains, objective) in index order.
std::vector<std::tuple<std::int64_t, std::string, double>> stored_evaluations(const std::string& path, std::int64_t id) {
  storage::ResultsReader reader(path);
  std::vector<std::tuple<std::int64_t, std::string, double>> rows;
  for (const auto& e : reader.campaign_evaluations(id)) rows.emplace_back(e.stage, e.point_key, e.objective);
  return rows;
}

TEST(TuneCampaign, ImprovesOnTheSeedGainsWithTheConstraintsMetOutOfSample) {
  const CampaignSpec spec = FakeSpec{}.parse();
  storage::ResultsStore store(":memory:");
  const optimize::CampaignSummary result = run_campaign(spec, store, fake_options());
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted) << result.message;
  EXPECT_TRUE(result.feasible_found);
  EXPECT_LT(result.best_in_sample.objective, result.reference_in_sample.objective - 2.0);
  EXPECT_NEAR(result.best_in_sample.point[0], -0.001, 2e-4);
  EXPECT_NEAR(result.best_in_sample.point[1], -0.004, 8e-4);
  EXPECT_LT(result.best_in_sample.point[2], 0.0195);  // pushed against the tension limit
  EXPECT_GT(result.best_in_sample.point[2], 0.015);
  ASSERT_TRUE(result.validated);
  EXPECT_EQ(result.best_validation.seeds.size(), 6u);
  EXPECT_LE(result.best_validation.constraint_values[0], 1200.0);
  EXPECT_LT(result.validation.difference.upper, 0.0);  // better out of sample, significantly
  EXPECT_EQ(result.reference_in_sample.point, (std::vector<double>{-0.0003, -0.003, 0.01}));
  ASSERT_EQ(result.stages.size(), 2u);
  EXPECT_EQ(result.stages[0].seeds, 3);
  EXPECT_EQ(result.stages[1].seeds, 6);
  // Every evaluation is in the store, with one run per seed.
  const auto stored = store.evaluations(result.campaign_id, true);
  EXPECT_EQ(static_cast<std::int64_t>(stored.size()), result.evaluations_computed);
  for (const auto& e : stored) {
    EXPECT_EQ(static_cast<std::int64_t>(e.runs.size()), e.seed_count);
    EXPECT_EQ(e.constraints.size(), 2u);
  }
  std::ostringstream report;
  report << result.full_report();
  for (const char* expected : {"best gains:", "seed paper gains:", "in sample (training[0:6], 6 seeds)",
                               "out of sample (validation[0:6], 6 fresh seeds)", "[95% CI]", "tension_max_n p95 <= 1200",
                               "constraints met out of sample: yes"}) {
    EXPECT_NE(report.str().find(expected), std::string::npos) << expected << " in\n" << report.str();
  }
  // The brief report is one line: the answer (the best point out of sample, feasibility and the
  // paired difference to the reference) before the full report's detail.
  const std::string brief = result.brief_report();
  EXPECT_EQ(brief.find('\n'), std::string::npos) << brief;
  for (const std::string& expected : {"id " + std::to_string(result.campaign_id), std::string("out of sample (feasible)"),
                                     std::string("best - reference ")}) {
    EXPECT_NE(brief.find(expected), std::string::npos) << expected << " in " << brief;
  }
}

// The progress line judges the stage's best point against the limit that applies to it: in
// sample the limit less its margin, and says so; gains print in shortest round-trip form.
TEST(TuneCampaign, TheProgressLineShowsTheAppliedLimitAndTheMargin) {
  const CampaignSpec spec = FakeSpec{}.parse();
  storage::ResultsStore store(":memory:");
  std::ostringstream progress;
  optimize::CampaignOptions options = fake_options();
  options.progress = &progress;
  const optimize::CampaignSummary result = run_campaign(spec, store, options);
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted) << result.message;
  const std::string text = progress.str();
  const double applied = spec.constraints[0].effective_limit(true);  // 1200 - 2 % of 1200
  EXPECT_EQ(applied, 1176.0);
  EXPECT_NE(text.find("<= 1176 (limit 1200 less the 2 % in-sample margin)"), std::string::npos) << text;
  // On the validation stage (when a line of it is printed: lines come every 10 %) the plain limit
  // applies, without a margin note.
  if (const std::size_t validation = text.rfind("validation:"); validation != std::string::npos) {
    const std::string last = text.substr(validation, text.find('\n', validation) - validation);
    EXPECT_NE(last.find("<= 1200 "), std::string::npos) << last;
    EXPECT_EQ(last.find("margin"), std::string::npos) << last;
  }
  // No line claims "x <= x VIOLATED" for equal printed numbers.
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    const std::size_t at = line.find(" VIOLATED");
    if (at == std::string::npos) continue;
    EXPECT_EQ(line.find("1176 <= 1176 "), std::string::npos) << line;
  }
}

TEST(TuneCampaign, StagesWarmStartFromTheBestPointAndReuseItsFlights) {
  const CampaignSpec spec = FakeSpec{}.parse();
  storage::ResultsStore store(":memory:");
  const optimize::CampaignSummary result = run_campaign(spec, store, fake_options());
  const auto stored = store.evaluations(result.campaign_id, true);
  const auto first_of_stage_2 = std::find_if(stored.begin(), stored.end(), [](const auto& e) { return e.stage == 1; });
  ASSERT_NE(first_of_stage_2, stored.end());
  EXPECT_EQ(first_of_stage_2->point_key, point_key(spec, result.stages[0].best.point));
  // Stage 2's seeds extend stage 1's: the warm start's first 3 flights were reused.
  EXPECT_GE(result.flights_reused, 3);
  const std::vector<std::uint64_t> six = training_seeds(spec, 6);
  EXPECT_EQ(training_seeds(spec, 3), std::vector<std::uint64_t>(six.begin(), six.begin() + 3));
}

TEST(TuneCampaign, OneAndTwoThreadsGiveBitIdenticalResults) {
  const CampaignSpec spec = FakeSpec{}.parse();
  // Uneven flight times so the two threads finish in varying order.
  const FlightSimulator uneven = [](const core::ClosedLoopScenario& scenario) {
    if (scenario.wind.turbulence.seed % 3 == 0) std::this_thread::sleep_for(std::chrono::microseconds(300));
    return fake_flight(scenario);
  };
  TemporaryDatabase one("one-thread.db"), two("two-threads.db");
  optimize::CampaignSummary a, b;
  std::int64_t id_a = 0, id_b = 0;
  {
    storage::ResultsStore store(one.str());
    optimize::CampaignOptions options = fake_options(1);
    options.simulator = uneven;
    a = run_campaign(spec, store, options);
    id_a = a.campaign_id;
  }
  {
    storage::ResultsStore store(two.str());
    optimize::CampaignOptions options = fake_options(2);
    options.simulator = uneven;
    b = run_campaign(spec, store, options);
    id_b = b.campaign_id;
  }
  expect_same_result(a, b);
  EXPECT_EQ(stored_evaluations(one.str(), id_a), stored_evaluations(two.str(), id_b));
}

TEST(TuneCampaign, AnInterruptedCampaignResumesWithoutRecomputingAndReachesTheSameResult) {
  const CampaignSpec spec = FakeSpec{}.parse();
  TemporaryDatabase whole("whole.db"), pieces("pieces.db");
  optimize::CampaignSummary uninterrupted;
  {
    storage::ResultsStore store(whole.str());
    uninterrupted = run_campaign(spec, store, fake_options());
  }
  ASSERT_EQ(uninterrupted.status, optimize::CampaignStatus::kCompleted);
  ASSERT_GT(uninterrupted.evaluations_computed, 20);

  CountingSimulator first, second;
  constexpr std::int64_t kStoredBeforeTheKill = 13;
  {
    storage::ResultsStore store(pieces.str());
    optimize::CampaignOptions options = fake_options();
    options.simulator = first.wrap(fake_flight);
    options.stop_after_new_evaluations = kStoredBeforeTheKill;
    const optimize::CampaignSummary interrupted = run_campaign(spec, store, options);
    EXPECT_EQ(interrupted.status, optimize::CampaignStatus::kInterrupted);
    EXPECT_EQ(interrupted.evaluations_computed, kStoredBeforeTheKill);
    EXPECT_FALSE(interrupted.resumed);
    std::ostringstream report;
    report << interrupted.full_report();
    EXPECT_NE(report.str().find("INTERRUPTED"), std::string::npos) << report.str();
  }
  optimize::CampaignSummary resumed;
  {
    storage::ResultsStore store(pieces.str());  // a new process, as after a kill
    optimize::CampaignOptions options = fake_options();
    options.simulator = second.wrap(fake_flight);
    resumed = run_campaign(spec, store, options);
  }
  EXPECT_TRUE(resumed.resumed);
  EXPECT_EQ(resumed.evaluations_reused, kStoredBeforeTheKill);
  EXPECT_EQ(resumed.evaluations_computed, uninterrupted.evaluations_computed - kStoredBeforeTheKill);
  EXPECT_EQ(resumed.campaign_id, 1);
  // No flight of the first part was flown again.
  for (const std::string& call : second.calls) EXPECT_EQ(first.calls.count(call), 0u) << call;
  for (const std::string& call : first.calls) EXPECT_EQ(first.calls.count(call), 1u) << call;
  EXPECT_EQ(static_cast<std::int64_t>(first.calls.size() + second.calls.size()), uninterrupted.flights_computed);
  expect_same_result(uninterrupted, resumed);
  EXPECT_EQ(stored_evaluations(whole.str(), 1), stored_evaluations(pieces.str(), 1));

  // A finished campaign run again computes nothing and reports the same.
  CountingSimulator third;
  storage::ResultsStore store(pieces.str());
  optimize::CampaignOptions options = fake_options();
  options.simulator = third.wrap(fake_flight);
  const optimize::CampaignSummary again = run_campaign(spec, store, options);
  EXPECT_EQ(again.evaluations_computed, 0);
  EXPECT_TRUE(third.calls.empty());
  expect_same_result(uninterrupted, again);
  EXPECT_EQ(store.job(1)->status, storage::JobStatus::kDone);
}

// A database written before the canonical hash holds the campaign under the hash of its raw
// text: the same text still resumes it. A campaign stored under the canonical hash resumes from
// the same spec with a comment added.
TEST(TuneCampaign, ACampaignStoredUnderTheOldTextHashStillResumes) {
  const CampaignSpec spec = FakeSpec{}.parse();
  TemporaryDatabase database("old-hash.db");
  constexpr std::int64_t kStored = 5;
  {
    storage::ResultsStore store(database.str());
    optimize::CampaignProblem old_problem = campaign_problem(spec);
    old_problem.hash = spec.text_hash;  // what earlier versions stored
    old_problem.former_hashes.clear();
    optimize::CampaignOptions options = fake_options();
    options.stop_after_new_evaluations = kStored;
    const optimize::CampaignSummary interrupted = optimize::run_campaign(old_problem, store, options);
    ASSERT_EQ(interrupted.status, optimize::CampaignStatus::kInterrupted);
    ASSERT_EQ(store.job(interrupted.campaign_id)->spec_hash, spec.text_hash);
  }
  storage::ResultsStore store(database.str());
  const optimize::CampaignSummary resumed = run_campaign(spec, store, fake_options());
  EXPECT_EQ(resumed.status, optimize::CampaignStatus::kCompleted);
  EXPECT_TRUE(resumed.resumed);
  EXPECT_EQ(resumed.campaign_id, 1);
  EXPECT_EQ(resumed.evaluations_reused, kStored);
  const CampaignSpec commented = parse_campaign_spec("# tuned on Thursday\n" + FakeSpec{}.text(), "fake.toml");
  EXPECT_EQ(commented.hash, spec.hash);
  EXPECT_NE(commented.text_hash, spec.text_hash);

  // A campaign stored under the canonical hash resumes from the commented spec.
  TemporaryDatabase fresh("new-hash.db");
  storage::ResultsStore new_store(fresh.str());
  optimize::CampaignOptions options = fake_options();
  options.stop_after_new_evaluations = kStored;
  ASSERT_EQ(run_campaign(spec, new_store, options).status, optimize::CampaignStatus::kInterrupted);
  EXPECT_EQ(new_store.job(1)->spec_hash, spec.hash);
  const optimize::CampaignSummary after_comment = run_campaign(commented, new_store, fake_options());
  EXPECT_TRUE(after_comment.resumed);
  EXPECT_EQ(after_comment.campaign_id, 1);
  EXPECT_EQ(after_comment.evaluations_reused, kStored);
  expect_same_result(after_comment, resumed);
}

TEST(TuneCampaign, ACancelStopsBeforeTheNextEvaluationAndKeepsWhatIsStored) {
  const CampaignSpec spec = FakeSpec{}.parse();
  storage::ResultsStore store(":memory:");
  std::atomic<bool> cancel{false};
  std::atomic<int> flights{0};
  optimize::CampaignOptions options = fake_options(1);  // one thread: the flights after the 10th are not started
  options.cancel = &cancel;
  options.simulator = [&](const core::ClosedLoopScenario& scenario) {
    if (++flights == 10) cancel.store(true);  // Ctrl-C during the 4th evaluation
    return fake_flight(scenario);
  };
  const optimize::CampaignSummary result = run_campaign(spec, store, options);
  EXPECT_EQ(result.status, optimize::CampaignStatus::kInterrupted);
  EXPECT_NE(result.message.find("interrupted"), std::string::npos) << result.message;
  EXPECT_EQ(flights.load(), 10);
  EXPECT_EQ(store.evaluations(result.campaign_id).size(), 3u);  // the 4th was not stored
  EXPECT_EQ(store.job(result.campaign_id)->status, storage::JobStatus::kActive);
}

TEST(TuneCampaign, AnInfeasibleConstraintSetEndsWithAClearReport) {
  FakeSpec fake;
  fake.tension_limit = "900.0";  // tension >= 1040 N everywhere in the box
  const CampaignSpec spec = fake.parse();
  storage::ResultsStore store(":memory:");
  const optimize::CampaignSummary result = run_campaign(spec, store, fake_options());
  EXPECT_EQ(result.status, optimize::CampaignStatus::kCompleted);
  EXPECT_FALSE(result.feasible_found);
  EXPECT_NE(result.message.find("no feasible point found"), std::string::npos) << result.message;
  EXPECT_NE(result.message.find("tension_max_n p95"), std::string::npos) << result.message;
  EXPECT_NEAR(result.best_in_sample.point[2], 0.005, 1e-4);  // the least infeasible: the lowest k3
  std::ostringstream report;
  report << result.full_report();
  EXPECT_NE(report.str().find("INFEASIBLE: no feasible point found"), std::string::npos) << report.str();
  EXPECT_NE(report.str().find("NOT MET"), std::string::npos) << report.str();
}

TEST(TuneCampaign, ExceptionsAndFailedFlightsBecomeFinitePenaltiesAndRecordedFailures) {
  // Start where, of the three training seeds (noise u = 0.255, 0.164, 0.275), the second throws
  // and the first does not complete.
  FakeSpec fake;
  fake.k1_initial = "0.00036";
  fake.k2_initial = "-0.0008";
  const CampaignSpec spec = fake.parse();
  storage::ResultsStore store(":memory:");
  optimize::CampaignOptions options = fake_options();
  options.simulator = troubled_flight;
  const optimize::CampaignSummary result = run_campaign(spec, store, options);
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted) << result.message;
  const auto stored = store.evaluations(result.campaign_id, true);
  ASSERT_FALSE(stored.empty());
  const auto& start = stored.front();
  EXPECT_EQ(start.status, "failures");
  EXPECT_EQ(start.failure_count, 2);
  EXPECT_GT(start.objective, spec.objective.failure_value * 2 / 3);  // failed seeds got the failure value
  EXPECT_NE(start.runs[1].failure_reason.find("the simulation threw: simulated blow-up"), std::string::npos);
  EXPECT_NE(start.runs[0].failure_reason.find("ground strike"), std::string::npos);
  EXPECT_FALSE(start.runs[2].failed);
  EXPECT_DOUBLE_EQ(start.constraints[1].value, static_cast<double>(start.failure_count) / 3);  // failure_rate
  bool saw_throw = false, saw_crash = false;
  for (const auto& e : stored) {
    EXPECT_TRUE(std::isfinite(e.objective));
    for (const auto& run : e.runs) {
      saw_throw = saw_throw || run.failure_reason.find("the simulation threw: simulated blow-up") != std::string::npos;
      saw_crash = saw_crash || run.failure_reason.find("ground strike") != std::string::npos;
    }
  }
  EXPECT_TRUE(saw_throw);
  EXPECT_TRUE(saw_crash);
  // The optimiser escapes to the feasible, failure-free region.
  EXPECT_TRUE(result.feasible_found);
  EXPECT_EQ(result.best_in_sample.failures, 0);
}

TEST(TuneCampaign, NonFiniteMetricsAreRecordedFailuresWithTheFailureValue) {
  FakeSpec fake;
  fake.max_evaluations = "1";
  fake.stages = "[4]";
  fake.validation_seeds = 0;
  fake.k3_initial = "0.048";  // the troubled simulator's NaN deficit
  const CampaignSpec spec = fake.parse();
  storage::ResultsStore store(":memory:");
  optimize::CampaignOptions options = fake_options();
  options.simulator = troubled_flight;
  const optimize::CampaignSummary result = run_campaign(spec, store, options);
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted) << result.message;
  EXPECT_FALSE(result.validated);
  const auto stored = store.evaluations(result.campaign_id, true);
  ASSERT_GE(stored.size(), 1u);
  EXPECT_EQ(stored[0].failure_count, 4);
  EXPECT_DOUBLE_EQ(stored[0].objective, 1000.0);
  for (const auto& run : stored[0].runs) {
    EXPECT_NE(run.failure_reason.find("metric altitude_deficit_mean_m is not finite"), std::string::npos) << run.failure_reason;
    EXPECT_NE(run.metrics_json.find("\"altitude_deficit_mean_m\":null"), std::string::npos) << run.metrics_json;
  }
  std::ostringstream report;
  report << result.full_report();
  EXPECT_NE(report.str().find("not validated"), std::string::npos) << report.str();
}

TEST(TuneCampaign, AnInvalidPointIsAPenalisedEvaluationNotAnError) {
  // k1 + k2 + k3 <= 0 is refused by the scenario's validation; DIRECT's second sampling step
  // (k3 at a sixth of its log range, k1 and k2 central) lands there.
  FakeSpec fake;
  fake.algorithm = "GN_DIRECT_L";
  fake.max_evaluations = "20";
  fake.stages = "[2]";
  fake.validation_seeds = 2;
  fake.k3_lower = "0.0005";
  const CampaignSpec spec = fake.parse();
  EXPECT_THROW(scenario_for_point(spec, {-0.003, -0.01, 0.0005}, 1), SpecError);
  storage::ResultsStore store(":memory:");
  CountingSimulator counting;
  optimize::CampaignOptions options = fake_options();
  options.simulator = counting.wrap(fake_flight);
  const optimize::CampaignSummary result = run_campaign(spec, store, options);
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted);
  int invalid = 0;
  for (const auto& e : store.evaluations(result.campaign_id, true)) {
    if (e.status != "invalid") continue;
    ++invalid;
    EXPECT_NE(e.message.find("k1 + k2 + k3 > 0"), std::string::npos) << e.message;
    EXPECT_EQ(e.failure_count, e.seed_count);
    EXPECT_DOUBLE_EQ(e.objective, 1000.0);
    EXPECT_DOUBLE_EQ(e.constraints[1].value, 1.0);
    EXPECT_FALSE(e.feasible);
  }
  EXPECT_GT(invalid, 0);
  EXPECT_TRUE(result.feasible_found);
  // Nothing was flown for an invalid point.
  EXPECT_EQ(static_cast<std::int64_t>(counting.calls.size()), result.flights_computed);
}

TEST(TuneCampaign, TheWatchdogEndsTheOptimisationAndStillValidates) {
  FakeSpec fake;
  fake.extra = "max_time_s = 0.3\n";
  const CampaignSpec spec = fake.parse();
  storage::ResultsStore store(":memory:");
  optimize::CampaignOptions options = fake_options();
  options.simulator = [](const core::ClosedLoopScenario& scenario) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    return fake_flight(scenario);
  };
  const auto began = std::chrono::steady_clock::now();
  const optimize::CampaignSummary result = run_campaign(spec, store, options);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  EXPECT_EQ(result.status, optimize::CampaignStatus::kCompleted);
  EXPECT_TRUE(result.watchdog_fired);
  EXPECT_LT(seconds, 3.0);
  EXPECT_TRUE(result.validated);
  EXPECT_LT(result.evaluations_asked, 30);
  std::ostringstream report;
  report << result.full_report();
  EXPECT_NE(report.str().find("watchdog"), std::string::npos) << report.str();
}

TEST(TuneCampaign, EveryAlgorithmRunsOnTheCampaign) {
  for (const std::string algorithm : {"LN_BOBYQA", "LN_SBPLX", "GN_ISRES", "GN_DIRECT_L", "G_MLSL_LDS", "AUGLAG"}) {
    FakeSpec fake;
    fake.algorithm = algorithm;
    fake.max_evaluations = "40";
    fake.stages = "[2]";
    fake.validation_seeds = 2;
    if (algorithm == "G_MLSL_LDS" || algorithm == "AUGLAG") fake.extra = "local_algorithm = \"LN_COBYLA\"\n";
    const CampaignSpec spec = fake.parse();
    storage::ResultsStore store(":memory:");
    const optimize::CampaignSummary result = run_campaign(spec, store, fake_options());
    EXPECT_EQ(result.status, optimize::CampaignStatus::kCompleted) << algorithm;
    EXPECT_LE(result.stages[0].evaluations, 40) << algorithm;
    EXPECT_TRUE(result.feasible_found) << algorithm;
    if (algorithm != "GN_ISRES") {  // ISRES's population alone is 80 points: 40 are random
      EXPECT_LT(result.best_in_sample.objective, result.reference_in_sample.objective) << algorithm;
    }
  }
}

TEST(TuneCampaign, MultiStartRunsEveryStartOnStageOne) {
  FakeSpec fake;
  fake.extra = "starts = 3\n";
  const CampaignSpec spec = fake.parse();
  ASSERT_EQ(spec.starts, 3);
  storage::ResultsStore store(":memory:");
  const optimize::CampaignSummary result = run_campaign(spec, store, fake_options());
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted);
  EXPECT_EQ(result.stages[0].terminations.size(), 3u);
  EXPECT_EQ(result.stages[1].terminations.size(), 1u);
  EXPECT_GT(result.stages[0].evaluations, 30);
}

}  // namespace
}  // namespace autogyro::jobs

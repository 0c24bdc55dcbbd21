// autogyro serve's API and pages (jobs/results_service.h) through httplib's client against a
// server on a loopback port started here: every endpoint, the errors, the token, hostile names,
// and 8 clients polling while a worker stores. Quick tier (short flights).
#include "jobs/results_service.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "batch/worker.h"
#include "jobs/job_spec.h"
#include "tests/support/worker_test_support.h"

// Last: it includes <resolv.h>, whose _res macro breaks Eigen's headers if they follow.
#include <httplib.h>

namespace autogyro::jobs {
namespace {

using json = nlohmann::json;
using namespace testing_support;

const std::string kHostile = "<script>alert('x')</script> & \"quoted\"";

// A spec with a hostile name, `runs` flights of `duration_s`.
std::string hostile_spec(int runs, double duration_s) {
  std::string spec = tiny_spec(runs, duration_s);
  const std::string plain = "name = \"tiny\"\nruns";
  spec.replace(spec.find(plain), plain.size(), "name = \"<script>alert('x')</script> & \\\"quoted\\\"\"\nruns");
  return spec;
}

// A server on a free loopback port over `db`, stopped and joined when destroyed.
struct Server {
  ResultsService service;
  int port = 0;
  std::thread thread;
  explicit Server(ServiceOptions options) : service((options.port = 0, options)) {
    port = service.bind();
    thread = std::thread([this] { service.run(); });
  }
  ~Server() {
    service.stop();
    thread.join();
  }
  httplib::Client client() const {
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(30, 0);
    return c;
  }
};

ServiceOptions options_for(const std::string& db) {
  ServiceOptions options;
  options.database_path = db;
  options.plot_threads = 1;
  return options;
}

json body_of(const httplib::Result& result) {
  EXPECT_TRUE(result) << "no answer";
  if (!result) return json();
  return json::parse(result->body, nullptr, false);
}

class ServiceApi : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Per process: CTest runs each test of the suite in its own process, side by side.
    dir_ = fresh_directory("service-api-" + std::to_string(::getpid()));
    write_text(dir_ + "/hostile.toml", hostile_spec(3, 10.0));
    db_ = dir_ + "/R.db";
    ASSERT_EQ(cli({"submit", dir_ + "/hostile.toml", "--db", db_}).exit_code, 0);
    ASSERT_EQ(cli({"submit", dir_ + "/hostile.toml", "--db", db_}).exit_code, 0);
    const CliOutcome worked = cli({"--quiet", "worker", "--once", "--db", db_});
    ASSERT_EQ(worked.exit_code, 0) << worked.err;
  }
  static std::string dir_, db_;
};
std::string ServiceApi::dir_, ServiceApi::db_;

TEST_F(ServiceApi, EveryReadEndpointAnswersWithTheStoredResults) {
  Server server(options_for(db_));
  httplib::Client client = server.client();

  const json jobs = body_of(client.Get("/api/jobs"));
  ASSERT_EQ(jobs["jobs"].size(), 2u);
  EXPECT_EQ(jobs["jobs"][0]["name"], kHostile) << "names are JSON-encoded whole";
  EXPECT_EQ(jobs["jobs"][0]["done"], 3);
  EXPECT_EQ(jobs["jobs"][0]["links"]["page"], "/jobs/1");

  const json job = body_of(client.Get("/api/jobs/1"));
  EXPECT_NE(job["spec_text"].get<std::string>().find("[scenario]"), std::string::npos);

  // Runs, paged by run index.
  const json first = body_of(client.Get("/api/jobs/1/runs?limit=2"));
  ASSERT_EQ(first["runs"].size(), 2u);
  EXPECT_EQ(first["total"], 3);
  EXPECT_EQ(first["next_offset"], 2);
  EXPECT_EQ(first["runs"][0]["status"], "done");
  EXPECT_TRUE(first["runs"][0]["parameters"].contains("controller.adaptive.k1"));
  EXPECT_TRUE(first["runs"][0]["metrics"].contains("tension_max_n"));
  const json rest = body_of(client.Get("/api/jobs/1/runs?offset=2&limit=2"));
  ASSERT_EQ(rest["runs"].size(), 1u);
  EXPECT_TRUE(rest["next_offset"].is_null());

  // Runs finished after a cursor: all of them from the empty cursor, none after the last.
  const json all = body_of(client.Get("/api/jobs/1/runs?after="));
  ASSERT_EQ(all["runs"].size(), 3u);
  const json none = body_of(client.Get(("/api/jobs/1/runs?after=" + all["cursor"].get<std::string>()).c_str()));
  EXPECT_EQ(none["runs"].size(), 0u);
  EXPECT_EQ(none["cursor"], all["cursor"]);

  // One run, its series with the registry's unit.
  const json run = body_of(client.Get("/api/jobs/1/runs/0"));
  EXPECT_EQ(run["run_index"], 0);
  EXPECT_TRUE(run["solver"].contains("steps"));
  ASSERT_FALSE(run["series"].empty());
  const json series = body_of(client.Get("/api/jobs/1/runs/0/series/z_m"));
  EXPECT_EQ(series["unit"], "m");
  EXPECT_EQ(series["label"], "altitude z");
  EXPECT_EQ(series["count"].get<std::size_t>(), series["samples"].size());
  EXPECT_GT(series["samples"][0].get<double>(), 100.0);

  // The outputs registry, the dashboard's cursor, regressions (none stored).
  const json outputs = body_of(client.Get("/api/outputs"));
  EXPECT_GT(outputs["outputs"].size(), 60u);
  const json dashboard = body_of(client.Get("/api/dashboard"));
  EXPECT_TRUE(dashboard["changed"].get<bool>());
  EXPECT_EQ(dashboard["jobs"].size(), 2u);
  const json unchanged = body_of(client.Get(("/api/dashboard?after=" + dashboard["cursor"].get<std::string>()).c_str()));
  EXPECT_FALSE(unchanged["changed"].get<bool>());
  EXPECT_FALSE(unchanged.contains("jobs")) << "an unchanged poll carries no job list";
  EXPECT_EQ(body_of(client.Get("/api/regressions"))["regressions"].size(), 0u);
}

TEST_F(ServiceApi, PagesAreBuiltOnDemandEscapedAndCachedWithTheirTables) {
  Server server(options_for(db_));
  httplib::Client client = server.client();
  for (const char* path : {"/", "/jobs/1", "/jobs/1/runs/0", "/compare?a=1&b=2", "/regression", "/static/live.js"}) {
    const httplib::Result page = client.Get(path);
    ASSERT_TRUE(page) << path;
    EXPECT_EQ(page->status, 200) << path << ": " << page->body.substr(0, 300);
    EXPECT_EQ(page->body.find("<script>alert"), std::string::npos) << path << " shows a hostile name unescaped";
    EXPECT_NE(page->get_header_value("Content-Security-Policy").find("script-src 'self'"), std::string::npos);
  }
  const httplib::Result job = client.Get("/jobs/1");
  EXPECT_NE(job->body.find("&lt;script&gt;alert"), std::string::npos) << "the job's name, escaped";
  EXPECT_NE(job->body.find("href=\"job-1-runs.csv\""), std::string::npos);
  const httplib::Result table = client.Get("/jobs/job-1-runs.csv");
  ASSERT_TRUE(table);
  EXPECT_EQ(table->status, 200);
  EXPECT_EQ(table->body.rfind("run_index,", 0), 0u);
  const httplib::Result again = client.Get("/jobs/1");
  EXPECT_EQ(again->body, job->body) << "the cached page, the job unchanged";
}

TEST_F(ServiceApi, BadRequestsGetAClearErrorAndNoPathReachesTheDisk) {
  Server server(options_for(db_));
  httplib::Client client = server.client();
  const std::vector<std::pair<std::string, int>> cases = {
      {"/api/jobs/99", 404},
      {"/api/jobs/1/runs?limit=5000", 400},
      {"/api/jobs/1/runs?offset=-1", 400},
      {"/api/jobs/1/runs?after=garbage", 400},
      {"/api/jobs/99999999999999999999", 400},
      {"/api/jobs/1/runs/0/series/nope", 404},
      {"/api/jobs/1/runs/77", 404},
      {"/api/jobs/1/evaluations", 404},
      {"/jobs/99", 404},
      {"/jobs/job-9-runs.csv", 404},
      {"/jobs/../../etc/passwd", 404},
      {"/compare?a=1", 400},
      {"/campaigns/1", 404},
      {"/nope", 404},
  };
  for (const auto& [path, status] : cases) {
    const httplib::Result result = client.Get(path.c_str());
    ASSERT_TRUE(result) << path;
    EXPECT_EQ(result->status, status) << path << ": " << result->body.substr(0, 200);
    EXPECT_LT(result->body.size(), 8000u) << path;  // a message, not a dump
    EXPECT_EQ(result->body.find("/etc/passwd\n"), std::string::npos);
  }
  const json limit = body_of(client.Get("/api/jobs/1/runs?limit=5000"));
  EXPECT_NE(limit["error"].get<std::string>().find("from 1 to 1000"), std::string::npos) << limit;
  const httplib::Result post = client.Post("/api/jobs", "x = 1", "application/toml");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 403) << "writes need --allow-submit";
}

TEST(ServiceSecurity, NonLoopbackAddressesAndWritesNeedAToken) {
  const std::string dir = fresh_directory("service-security");
  write_text(dir + "/tiny.toml", tiny_spec(1, 5.0));
  ASSERT_EQ(cli({"submit", dir + "/tiny.toml", "--db", dir + "/R.db"}).exit_code, 0);
  ServiceOptions options = options_for(dir + "/R.db");
  options.host = "0.0.0.0";
  EXPECT_THROW(ResultsService service(options), std::invalid_argument);
  options.host = "127.0.0.1";
  options.allow_submit = true;
  EXPECT_THROW(ResultsService service(options), std::invalid_argument);
  options.database_path = dir + "/missing.db";
  options.token = "0123456789abcdef0123";
  EXPECT_THROW(ResultsService service(options), std::invalid_argument);
  const CliOutcome serve = cli({"serve", "--db", dir + "/R.db", "--listen", "0.0.0.0:0"});
  EXPECT_EQ(serve.exit_code, 2);
  EXPECT_NE(serve.err.find("not a loopback address"), std::string::npos) << serve.err;
}

TEST(ServiceSubmit, ASpecIsSubmittedWithTheTokenAndRefusedWithTheCliErrors) {
  const std::string dir = fresh_directory("service-submit");
  write_text(dir + "/tiny.toml", tiny_spec(2, 5.0));
  const std::string db = dir + "/R.db";
  ASSERT_EQ(cli({"submit", dir + "/tiny.toml", "--db", db}).exit_code, 0);
  ServiceOptions options = options_for(db);
  options.allow_submit = true;
  options.token = "0123456789abcdef0123";
  Server server(options);
  httplib::Client client = server.client();
  const std::string spec = tiny_spec(4, 5.0);
  EXPECT_EQ(client.Post("/api/jobs", spec, "application/toml")->status, 401);
  EXPECT_EQ(client.Post("/api/jobs", {{"Authorization", "Bearer wrong-token-wrong-token"}}, spec, "application/toml")->status, 401);
  const httplib::Headers auth = {{"Authorization", "Bearer " + options.token}};
  const httplib::Result created = client.Post("/api/jobs", auth, spec, "application/toml");
  ASSERT_TRUE(created);
  EXPECT_EQ(created->status, 201) << created->body;
  EXPECT_EQ(json::parse(created->body)["job"], 2);
  EXPECT_EQ(body_of(client.Get("/api/jobs"))["jobs"].size(), 2u);
  // A bad spec: the CLI's message (file, line:column, key, value, what is allowed); nothing stored.
  const httplib::Result bad = client.Post("/api/jobs", auth, "[job]\nruns = -3\n", "application/toml");
  ASSERT_TRUE(bad);
  EXPECT_EQ(bad->status, 400);
  const std::string message = json::parse(bad->body)["error"];
  EXPECT_NE(message.find("the submitted spec"), std::string::npos) << message;
  EXPECT_NE(message.find("runs"), std::string::npos) << message;
  EXPECT_EQ(body_of(client.Get("/api/jobs"))["jobs"].size(), 2u);
  // Cancel and resume.
  const json cancelled = body_of(client.Post("/api/jobs/2/cancel", auth, "", "text/plain"));
  EXPECT_EQ(cancelled["cancelled"], 4);
  const json resumed = body_of(client.Post("/api/jobs/2/resume", auth, "", "text/plain"));
  EXPECT_EQ(resumed["requeued"], 4);
  // A body over the bound.
  const httplib::Result huge = client.Post("/api/jobs", auth, std::string(2 << 20, 'x'), "application/toml");
  ASSERT_TRUE(huge);
  EXPECT_EQ(huge->status, 413);
}

TEST(ServiceLoad, EightClientsPollWhileAWorkerStores) {
  const std::string dir = fresh_directory("service-load");
  write_text(dir + "/tiny.toml", tiny_spec(8, 20.0));
  const std::string db = dir + "/R.db";
  ASSERT_EQ(cli({"submit", dir + "/tiny.toml", "--db", db}).exit_code, 0);
  Server server(options_for(db));
  std::atomic<bool> stop{false};
  std::atomic<int> answers{0}, failures{0};
  std::vector<std::thread> clients;
  for (int k = 0; k < 8; ++k) {
    clients.emplace_back([&, k] {
      httplib::Client client = server.client();
      std::int64_t last_done = 0;
      for (int poll = 0; poll < 400 && !stop; ++poll) {
        const httplib::Result result = client.Get(k % 2 ? "/api/dashboard" : "/api/jobs/1/runs?limit=100");
        if (!result || result->status != 200) {
          ++failures;
          continue;
        }
        ++answers;
        if (k % 2) {
          const json body = json::parse(result->body);
          const std::int64_t done = body["jobs"][0]["done"];
          if (done < last_done) ++failures;  // a reader never goes back in time
          last_done = done;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  const CliOutcome worked = cli({"--quiet", "worker", "--once", "--threads", "1", "--db", db});
  stop = true;
  for (std::thread& client : clients) client.join();
  EXPECT_EQ(worked.exit_code, 0) << worked.err;
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(answers.load(), 8);
  const json final_state = body_of(server.client().Get("/api/jobs/1"));
  EXPECT_EQ(final_state["done"], 8);
}

}  // namespace
}  // namespace autogyro::jobs

#include "jobs/results_service.h"

#include <fmt/format.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "core/outputs.h"
#include "jobs/campaign_spec.h"
#include "jobs/cli_checks.h"
#include "jobs/compare_command.h"
#include "jobs/job_spec.h"
#include "jobs/job_status.h"
#include "jobs/report_command.h"
#include "jobs/service_commands.h"
#include "reports/dashboard_page.h"
#include "reports/failure_reasons.h"
#include "reports/html_report.h"
#include "reports/job_comparison.h"
#include "reports/report_page.h"
#include "storage/digest.h"
#include "storage/regression_store.h"
#include "storage/results_store.h"

// Last: it includes <resolv.h>, whose _res macro breaks Eigen's headers if they follow.
#include <httplib.h>

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr std::int64_t kDefaultPage = 100;
constexpr std::int64_t kLargestPage = 1000;
constexpr const char* kSecurityPolicy =
    "default-src 'none'; script-src 'self'; style-src 'unsafe-inline'; img-src 'self' data:; connect-src 'self'; "
    "form-action 'self'; base-uri 'none'; frame-ancestors 'none'";

// A request the service refuses: its HTTP status and the message.
struct RequestError {
  int status;
  std::string message;
};

json number_or_null(std::optional<double> value) {
  return value && std::isfinite(*value) ? json(*value) : json(nullptr);
}

json object_or_empty(const std::string& text) {
  if (text.empty()) return json::object();
  json parsed = json::parse(text, nullptr, false);
  return parsed.is_discarded() ? json(text) : parsed;
}

// A whole-number query or path value under the CLI's id rule (jobs/cli_checks.h).
std::int64_t whole(const std::string& text, const std::string& what, std::int64_t lowest, std::int64_t highest) {
  const std::string problem = whole_number_problem(text, what, lowest, highest);
  if (!problem.empty()) throw RequestError{400, problem};
  return std::stoll(text[0] == '+' ? text.substr(1) : text);
}

std::int64_t parameter(const httplib::Request& request, const std::string& name, std::int64_t fallback, std::int64_t lowest,
                       std::int64_t highest) {
  if (!request.has_param(name.c_str())) return fallback;
  return whole(request.get_param_value(name.c_str()), fmt::format("'{}'", name), lowest, highest);
}

void send_json(httplib::Response& response, int status, const json& body) {
  response.status = status;
  response.set_header("Cache-Control", "no-store");
  response.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), "application/json");
}

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Constant-time comparison of a presented token with the configured one.
bool same_token(const std::string& presented, const std::string& token) {
  if (token.empty() || presented.size() != token.size()) return false;
  unsigned char difference = 0;
  for (std::size_t k = 0; k < token.size(); ++k) difference |= static_cast<unsigned char>(presented[k] ^ token[k]);
  return difference == 0;
}

json run_json(const storage::RunRecord& run, const std::map<std::string, std::optional<double>>* metrics) {
  json out = {{"run_index", run.run_index},
              {"seed", run.seed},
              {"seed_text", std::to_string(run.seed)},
              {"status", storage::to_string(run.status)},
              {"failure_reason", run.failure_reason},
              {"attempts", run.attempts},
              {"worker", run.lease_owner},
              {"parameters", object_or_empty(run.parameters_json)},
              {"started_at", number_or_null(run.started_at)},
              {"finished_at", number_or_null(run.finished_at)},
              {"wall_time_s", number_or_null(run.wall_time_s)}};
  if (metrics != nullptr) {
    json values = json::object();
    for (const auto& [name, value] : *metrics) values[name] = number_or_null(value);
    out["metrics"] = values;
  }
  return out;
}

json output_json(const core::OutputInfo& info) {
  return {{"name", info.kind == core::OutputKind::kLevelMetric ? "level_K_" + info.name : info.name},
          {"kind", core::to_string(info.kind)},
          {"unit", info.unit},
          {"label", info.label},
          {"description", info.description},
          {"better", core::to_string(info.better)},
          {"flag", info.flag},
          {"every_flight", info.every_flight}};
}

}  // namespace

bool is_loopback_host(const std::string& host) {
  return host == "localhost" || host == "::1" || host == "[::1]" || host.rfind("127.", 0) == 0;
}

struct ResultsService::Impl {
  ServiceOptions options;
  httplib::Server server;
  fs::path cache;  // the built pages and their tables (a private temporary folder)
  std::mutex cache_mutex;
  std::map<std::string, std::string> fingerprints;             // page key -> what it was built from
  std::map<std::string, std::shared_ptr<std::mutex>> builders;  // page key -> its build lock

  explicit Impl(ServiceOptions given) : options(std::move(given)) {
    std::string pattern = (fs::temp_directory_path() / "autogyro-serve-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("cannot create a temporary folder for the page cache");
    cache = pattern;
  }
  ~Impl() {
    std::error_code ignored;
    fs::remove_all(cache, ignored);
  }

  storage::ResultsReader reader() const { return storage::ResultsReader(options.database_path); }

  bool authorized(const httplib::Request& request) const {
    if (options.token.empty()) return false;
    const std::string header = request.get_header_value("Authorization");
    if (header.rfind("Bearer ", 0) == 0 && same_token(header.substr(7), options.token)) return true;
    const std::string cookies = request.get_header_value("Cookie");
    static const std::regex cookie(R"((?:^|;\s*)autogyro_token=([^;]*))");
    std::smatch match;
    return std::regex_search(cookies, match, cookie) && same_token(match[1].str(), options.token);
  }
  bool reads_need_token() const { return !is_loopback_host(options.host); }

  // Runs `handler`, turning every exception into an error response: none leaves the handler.
  template <typename Handler>
  httplib::Server::Handler guarded(Handler handler, bool html) {
    return [this, handler, html](const httplib::Request& request, httplib::Response& response) {
      auto fail = [&](int status, const std::string& message) {
        if (html) {
          response.status = status;
          response.set_content(reports::service_page_html(fmt::format("Error {}", status), "<section><p class=\"warning\">" +
                                                                               reports::html_escape(message) + "</p></section>\n"),
                               "text/html; charset=utf-8");
        } else {
          send_json(response, status, {{"error", message}});
        }
      };
      try {
        handler(request, response);
      } catch (const RequestError& error) {
        fail(error.status, error.message);
      } catch (const reports::DesignMismatch& error) {
        fail(409, error.what());
      } catch (const reports::ReportError& error) {
        fail(404, error.what());
      } catch (const storage::StorageError& error) {
        fail(503, std::string("the results file cannot be read now: ") + error.what());
      } catch (const std::exception& error) {
        fail(500, error.what());
      } catch (...) {
        fail(500, "unknown error");
      }
    };
  }

  storage::JobSummary require_job(storage::ResultsReader& reader, std::int64_t id) const {
    std::optional<storage::JobSummary> summary = reader.job_summary(id);
    if (!summary) throw RequestError{404, fmt::format("no job {} in the results file", id)};
    return *summary;
  }

  // What a job's page is built from: when this changes, the cached page is stale.
  std::string fingerprint(storage::ResultsReader& reader, std::int64_t id) const {
    const storage::JobSummary s = require_job(reader, id);
    const storage::JobTiming timing = reader.job_timing(id);
    std::string text = fmt::format("{}|{}|{}|{}|{}|{}|{}|{}", id, storage::to_string(s.job.status), s.pending, s.running, s.done,
                                   s.failed, s.cancelled, timing.last_finished_at.value_or(0));
    if (s.job.kind == storage::JobKind::kCampaign) text += fmt::format("|{}", reader.campaign_evaluations(id).size());
    return text;
  }

  // The page `key` (a file name stem in the cache), built by `build` when its fingerprint changed.
  std::string page(const std::string& key, const std::string& print, const std::function<void(const std::string&)>& build) {
    std::shared_ptr<std::mutex> lock;
    {
      std::lock_guard<std::mutex> guard(cache_mutex);
      std::shared_ptr<std::mutex>& slot = builders[key];
      if (!slot) slot = std::make_shared<std::mutex>();
      lock = slot;
    }
    std::lock_guard<std::mutex> building(*lock);  // one build of a page at a time; others wait for it
    const fs::path file = cache / (key + ".html");
    {
      std::lock_guard<std::mutex> guard(cache_mutex);
      if (fingerprints[key] == print && fs::exists(file)) return read_file(file);
    }
    build(file.string());
    std::lock_guard<std::mutex> guard(cache_mutex);
    fingerprints[key] = print;
    return read_file(file);
  }

  json job_json(storage::ResultsReader& reader, const storage::JobSummary& summary, double now_s) const {
    const JobStatusReport report = job_status(reader, summary, now_s);
    json job = job_status_json(report);
    // The failure reasons grouped by kind (reasons that differ only in their numbers are one, with
    // those numbers' ranges), as the job page gives them: what the dashboard shows.
    std::vector<std::pair<std::string, std::int64_t>> parts;
    std::int64_t index = 0;
    for (const auto& [reason, count] : report.failure_reasons) {
      for (std::int64_t k = 0; k < count; ++k) parts.emplace_back(reason, index++);
    }
    json kinds = json::array();
    for (const reports::FailureReasonGroup& group : reports::group_failure_reasons(parts)) {
      kinds.push_back({{"reason", group.text}, {"count", group.runs.size()}});
    }
    job["failure_kinds"] = kinds;
    job["links"] = {{"page", summary.job.kind == storage::JobKind::kCampaign ? fmt::format("/campaigns/{}", summary.job.id)
                                                                              : fmt::format("/jobs/{}", summary.job.id)},
                    {"api", fmt::format("/api/jobs/{}", summary.job.id)},
                    {"runs", fmt::format("/api/jobs/{}/runs", summary.job.id)}};
    return job;
  }

  void routes() {
    server.Get("/favicon.ico", [](const httplib::Request&, httplib::Response& response) {
      response.set_header("Cache-Control", "max-age=86400");
      response.set_content(
          "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 16 16\"><circle cx=\"8\" cy=\"8\" r=\"7\" fill=\"#1f3b57\"/>"
          "<path d=\"M2 8h12M8 2v12\" stroke=\"#fff\" stroke-width=\"1.5\"/></svg>",
          "image/svg+xml");
    });
    server.Get("/static/live.js", [](const httplib::Request&, httplib::Response& response) {
      response.set_header("Cache-Control", "no-cache");
      response.set_content(reports::live_script(), "text/javascript; charset=utf-8");
    });
    server.Get("/", guarded(
                        [this](const httplib::Request& request, httplib::Response& response) {
                          if (request.has_param("token") && same_token(request.get_param_value("token"), options.token)) {
                            response.set_header("Set-Cookie", "autogyro_token=" + options.token +
                                                                  "; HttpOnly; SameSite=Strict; Path=/");
                            response.set_redirect("/", 303);
                            return;
                          }
                          response.set_content(reports::dashboard_html(fs::path(options.database_path).filename().string()),
                                               "text/html; charset=utf-8");
                        },
                        true));

    // ---- pages ----
    server.Get(R"(/jobs/(\d+))", guarded(
                                     [this](const httplib::Request& request, httplib::Response& response) {
                                       const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                                       storage::ResultsReader db = reader();
                                       const std::string print = fingerprint(db, id);
                                       const std::string html = page(fmt::format("job-{}", id), print, [&](const std::string& path) {
                                         write_report_page(options.database_path, id, path, std::nullopt, 0.95, options.plot_threads);
                                       });
                                       response.set_content(html, "text/html; charset=utf-8");
                                     },
                                     true));
    server.Get(R"(/jobs/(\d+)/runs/(\d+))",
               guarded(
                   [this](const httplib::Request& request, httplib::Response& response) {
                     const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                     const std::int64_t run = whole(request.matches[2], "a run index", 0, INT64_MAX);
                     storage::ResultsReader db = reader();
                     const std::string print = fingerprint(db, id);
                     const std::string html = page(fmt::format("job-{}-run-{}", id, run), print, [&](const std::string& path) {
                       write_report_page(options.database_path, id, path, run, 0.95, options.plot_threads);
                     });
                     response.set_content(html, "text/html; charset=utf-8");
                   },
                   true));
    server.Get("/compare", guarded(
                               [this](const httplib::Request& request, httplib::Response& response) {
                                 if (!request.has_param("a") || !request.has_param("b")) {
                                   throw RequestError{400, "give both jobs: /compare?a=ID&b=ID"};
                                 }
                                 const std::int64_t a = whole(request.get_param_value("a"), "job a", 1, INT64_MAX);
                                 const std::int64_t b = whole(request.get_param_value("b"), "job b", 1, INT64_MAX);
                                 storage::ResultsReader db = reader();
                                 const std::string print = fingerprint(db, a) + "/" + fingerprint(db, b);
                                 std::vector<std::string> allowed;  // ?allow=KEY, repeatable (compare --allow-different)
                                 for (std::size_t k = 0; k < request.get_param_value_count("allow"); ++k) {
                                   allowed.push_back(request.get_param_value("allow", k));
                                 }
                                 std::string key = fmt::format("compare-{}-{}", a, b);
                                 std::string allowed_text;  // (fmt::join trips GCC 12's -Wstringop-overflow)
                                 for (const std::string& allow : allowed) allowed_text += allow + "\n";
                                 if (!allowed.empty()) key += "-" + storage::sha256_hex(allowed_text).substr(0, 12);
                                 const std::string html = page(key, print, [&](const std::string& path) {
                                   try {
                                     write_comparison_page(options.database_path, a, b, path, 0.95, options.plot_threads, allowed);
                                   } catch (const std::invalid_argument& error) {
                                     throw RequestError{409, std::string(error.what()) + "; here: add &allow=KEY to the address"};
                                   }
                                 });
                                 response.set_content(html, "text/html; charset=utf-8");
                               },
                               true));
    server.Get(R"(/campaigns/(\d+))", guarded(
                                          [this](const httplib::Request& request, httplib::Response& response) {
                                            const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                                            storage::ResultsReader db = reader();
                                            const storage::JobSummary summary = require_job(db, id);
                                            if (summary.job.kind != storage::JobKind::kCampaign) {
                                              throw RequestError{404, fmt::format("job {} is not a tuning campaign: see /jobs/{}", id, id)};
                                            }
                                            response.set_content(reports::campaign_live_html(id), "text/html; charset=utf-8");
                                          },
                                          true));
    server.Get(R"(/campaigns/(\d+)/report)",
               guarded(
                   [this](const httplib::Request& request, httplib::Response& response) {
                     const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                     storage::ResultsReader db = reader();
                     const std::string print = fingerprint(db, id);
                     const std::string html = page(fmt::format("campaign-{}", id), print, [&](const std::string& path) {
                       write_report_page(options.database_path, id, path, std::nullopt, 0.95, options.plot_threads);
                     });
                     response.set_content(html, "text/html; charset=utf-8");
                   },
                   true));
    // A page's tables, by the names the page links them with (generated: no path from a request).
    server.Get(R"(/(?:jobs/(?:\d+/runs/)?|campaigns/\d+/)?((?:job|campaign|compare)-[0-9][A-Za-z0-9-]*\.csv))",
               guarded(
                   [this](const httplib::Request& request, httplib::Response& response) {
                     const fs::path file = cache / request.matches[1].str();
                     std::lock_guard<std::mutex> guard(cache_mutex);
                     if (!fs::is_regular_file(file)) throw RequestError{404, "no such table: open its page first"};
                     response.set_content(read_file(file), "text/csv; charset=utf-8");
                   },
                   true));
    server.Get("/regression", guarded(
                                  [this](const httplib::Request&, httplib::Response& response) {
                                    storage::ResultsReader db = reader();
                                    response.set_content(regression_page(storage::list_regressions(db.database(), 1000)),
                                                         "text/html; charset=utf-8");
                                  },
                                  true));

    // ---- the JSON API ----
    server.Get("/api/outputs", guarded(
                                   [](const httplib::Request&, httplib::Response& response) {
                                     json outputs = json::array();
                                     for (const auto* catalogue : {&core::metric_catalogue(), &core::series_catalogue(),
                                                                   &core::solver_catalogue()}) {
                                       for (const core::OutputInfo& info : *catalogue) outputs.push_back(output_json(info));
                                     }
                                     send_json(response, 200, {{"outputs", outputs}});
                                   },
                                   false));
    server.Get("/api/dashboard", guarded(
                                     [this](const httplib::Request& request, httplib::Response& response) {
                                       storage::ResultsReader db = reader();
                                       const double now_s = storage::wall_clock_seconds();
                                       json jobs = json::array();
                                       std::string state;
                                       for (const storage::JobSummary& summary : db.job_summaries()) {
                                         json job = job_json(db, summary, now_s);
                                         // The cursor: what the dashboard shows of each job, from the answer itself.
                                         state += json{job["id"], job["status"], job["pending"], job["running"], job["done"],
                                                       job["failed"], job["cancelled"], job["finished_at"],
                                                       job.contains("campaign") ? job["campaign"]["evaluations"] : json(nullptr)}
                                                      .dump();
                                         for (const json& lease : job["running_runs"]) {
                                           state += fmt::format("|{}:{}", lease["owner"].get<std::string>(),
                                                                lease["owner_state"].get<std::string>());
                                         }
                                         state += "\n";
                                         jobs.push_back(std::move(job));
                                       }
                                       const std::string cursor = storage::sha256_hex(state).substr(0, 16);
                                       const bool changed = !request.has_param("after") || request.get_param_value("after") != cursor;
                                       json body = {{"cursor", cursor}, {"changed", changed}, {"now_utc", iso8601_utc(now_s)}};
                                       if (changed) body["jobs"] = std::move(jobs);
                                       send_json(response, 200, body);
                                     },
                                     false));
    server.Get("/api/jobs", guarded(
                                [this](const httplib::Request&, httplib::Response& response) {
                                  storage::ResultsReader db = reader();
                                  const double now_s = storage::wall_clock_seconds();
                                  json jobs = json::array();
                                  for (const storage::JobSummary& summary : db.job_summaries()) jobs.push_back(job_json(db, summary, now_s));
                                  send_json(response, 200, {{"jobs", jobs}});
                                },
                                false));
    server.Get(R"(/api/jobs/(\d+))", guarded(
                                         [this](const httplib::Request& request, httplib::Response& response) {
                                           const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                                           storage::ResultsReader db = reader();
                                           const storage::JobSummary summary = require_job(db, id);
                                           json job = job_json(db, summary, storage::wall_clock_seconds());
                                           const std::optional<storage::JobRecord> record = db.job(id);
                                           job["spec_text"] = record ? record->spec_text : "";
                                           job["provenance"] = record ? object_or_empty(record->provenance_json) : json::object();
                                           send_json(response, 200, job);
                                         },
                                         false));
    server.Get(R"(/api/jobs/(\d+)/runs)", guarded([this](const httplib::Request& request, httplib::Response& response) { runs(request, response); }, false));
    server.Get(R"(/api/jobs/(\d+)/runs/(\d+))",
               guarded(
                   [this](const httplib::Request& request, httplib::Response& response) {
                     const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                     const std::int64_t index = whole(request.matches[2], "a run index", 0, INT64_MAX);
                     storage::ResultsReader db = reader();
                     require_job(db, id);
                     const std::vector<storage::RunRecord> found = db.runs_page(id, index, 1);
                     if (found.empty() || found.front().run_index != index) throw RequestError{404, fmt::format("job {} has no run {}", id, index)};
                     const storage::MetricTable metrics = db.metrics_of_runs(id, index, index);
                     const auto row = metrics.find(index);
                     const std::map<std::string, std::optional<double>> none;
                     json run = run_json(found.front(), row == metrics.end() ? &none : &row->second);
                     run["solver"] = object_or_empty(found.front().solver_json);
                     json channels = json::array();
                     for (const std::string& channel : db.series_channels(id, index)) {
                       const std::optional<core::OutputInfo> info = core::find_series(channel);
                       channels.push_back({{"channel", channel},
                                           {"unit", info ? info->unit : ""},
                                           {"label", info ? info->label : channel},
                                           {"href", fmt::format("/api/jobs/{}/runs/{}/series/{}", id, index, channel)}});
                     }
                     run["series"] = channels;
                     run["page"] = fmt::format("/jobs/{}/runs/{}", id, index);
                     send_json(response, 200, run);
                   },
                   false));
    server.Get(R"(/api/jobs/(\d+)/runs/(\d+)/series/([A-Za-z0-9_]+))",
               guarded(
                   [this](const httplib::Request& request, httplib::Response& response) {
                     const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                     const std::int64_t index = whole(request.matches[2], "a run index", 0, INT64_MAX);
                     const std::string channel = request.matches[3];
                     storage::ResultsReader db = reader();
                     require_job(db, id);
                     const std::optional<storage::SeriesRecord> series = db.series(id, index, channel);
                     if (!series) throw RequestError{404, fmt::format("job {} run {} has no series '{}'", id, index, channel)};
                     const std::optional<core::OutputInfo> info = core::find_series(series->channel);
                     json samples = json::array();
                     for (const double value : series->samples) samples.push_back(std::isfinite(value) ? json(value) : json(nullptr));
                     send_json(response, 200,
                               {{"job", id},
                                {"run_index", index},
                                {"channel", series->channel},
                                {"unit", info ? info->unit : series->unit},
                                {"label", info ? info->label : series->channel},
                                {"t0_s", series->t0_s},
                                {"dt_s", series->dt_s},
                                {"count", series->samples.size()},
                                {"samples", samples}});
                   },
                   false));
    server.Get(R"(/api/jobs/(\d+)/evaluations)",
               guarded(
                   [this](const httplib::Request& request, httplib::Response& response) {
                     const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                     const std::int64_t offset = parameter(request, "offset", 0, 0, INT64_MAX);
                     const std::int64_t limit = parameter(request, "limit", kDefaultPage, 1, kLargestPage);
                     storage::ResultsReader db = reader();
                     const storage::JobSummary summary = require_job(db, id);
                     if (summary.job.kind != storage::JobKind::kCampaign) {
                       throw RequestError{404, fmt::format("job {} is not a tuning campaign: it has runs (/api/jobs/{}/runs)", id, id)};
                     }
                     const std::vector<storage::CampaignEvaluationRecord> all = db.campaign_evaluations(id);
                     const std::optional<CampaignSpec> spec = stored_campaign_spec(db, id);  // none: the stored limits
                     json evaluations = json::array();
                     for (std::int64_t k = offset; k < static_cast<std::int64_t>(all.size()) && k < offset + limit; ++k) {
                       const storage::CampaignEvaluationRecord& e = all[static_cast<std::size_t>(k)];
                       json constraints = json::array();
                       const std::vector<double> applied = applied_constraint_limits(spec ? &*spec : nullptr, e);
                       for (std::size_t c = 0; c < e.constraints.size(); ++c) {
                         const storage::CampaignConstraintValue& value = e.constraints[c];
                         constraints.push_back({{"name", value.name}, {"value", number_or_null(value.value)}, {"limit", value.limit},
                                                {"applied_limit", applied[c]},
                                                {"met", std::isfinite(value.value) && value.value <= applied[c]}});
                       }
                       evaluations.push_back({{"evaluation_index", e.evaluation_index}, {"stage", e.stage},
                                              {"gains", object_or_empty(e.gains_json)}, {"seed_set", e.seed_set},
                                              {"seed_count", e.seed_count}, {"objective", number_or_null(e.objective)},
                                              {"feasible", e.feasible}, {"status", e.status},
                                              {"failure_count", e.failure_count}, {"message", e.message},
                                              {"wall_time_s", e.wall_time_s}, {"created_at", e.created_at},
                                              {"constraints", constraints}});
                     }
                     const std::int64_t next = offset + limit;
                     send_json(response, 200,
                               {{"job", id}, {"total", all.size()}, {"offset", offset}, {"limit", limit},
                                {"next_offset", next < static_cast<std::int64_t>(all.size()) ? json(next) : json(nullptr)},
                                {"evaluations", evaluations}});
                   },
                   false));
    server.Get("/api/regressions", guarded(
                                       [this](const httplib::Request& request, httplib::Response& response) {
                                         const std::int64_t limit = parameter(request, "limit", kDefaultPage, 1, kLargestPage);
                                         storage::ResultsReader db = reader();
                                         json list = json::array();
                                         for (const storage::RegressionRecord& r : storage::list_regressions(db.database(), limit)) {
                                           list.push_back({{"id", r.id}, {"suite", r.suite_name}, {"baseline", r.baseline_name},
                                                           {"created_at", r.created_at}, {"created_at_utc", iso8601_utc(r.created_at)},
                                                           {"verdict", r.verdict}, {"pass", r.pass_count},
                                                           {"diff", r.diff_count}, {"fail", r.fail_count}});
                                         }
                                         send_json(response, 200, {{"regressions", list}});
                                       },
                                       false));

    // ---- writes ----
    server.Post("/api/jobs", guarded(
                                 [this](const httplib::Request& request, httplib::Response& response) {
                                   require_write(request);
                                   JobSpec spec;
                                   try {
                                     spec = parse_job_spec(request.body, "the submitted spec");
                                   } catch (const std::invalid_argument& error) {
                                     throw RequestError{400, error.what()};
                                   }
                                   const std::int64_t id = submit_job_spec(spec, "submitted over HTTP from " + request.remote_addr,
                                                                           options.database_path);
                                   send_json(response, 201,
                                             {{"job", id}, {"name", spec.name}, {"runs", spec.run_count},
                                              {"links", {{"page", fmt::format("/jobs/{}", id)}, {"api", fmt::format("/api/jobs/{}", id)}}}});
                                 },
                                 false));
    for (const char* action : {"cancel", "resume"}) {
      const std::string verb = action;
      server.Post(fmt::format(R"(/api/jobs/(\d+)/{})", verb),
                  guarded(
                      [this, verb](const httplib::Request& request, httplib::Response& response) {
                        require_write(request);
                        const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
                        {
                          storage::ResultsReader db = reader();
                          require_job(db, id);
                        }
                        storage::ResultsStore store(options.database_path);
                        const std::int64_t changed = verb == "cancel" ? store.cancel_job(id) : store.resume_job(id);
                        send_json(response, 200, {{"job", id}, {verb == "cancel" ? "cancelled" : "requeued", changed}});
                      },
                      false));
    }
  }

  void require_write(const httplib::Request& request) const {
    if (!options.allow_submit) throw RequestError{403, "this server was started without --allow-submit: it only reads"};
    if (!authorized(request)) throw RequestError{401, "a write needs the server's token: Authorization: Bearer TOKEN"};
  }

  void runs(const httplib::Request& request, httplib::Response& response) {
    const std::int64_t id = whole(request.matches[1], "a job id", 1, INT64_MAX);
    const std::int64_t limit = parameter(request, "limit", kDefaultPage, 1, kLargestPage);
    storage::ResultsReader db = reader();
    const storage::JobSummary summary = require_job(db, id);
    std::vector<storage::RunRecord> page;
    json body = {{"job", id}, {"total", summary.job.run_count}, {"limit", limit}};
    if (request.has_param("after")) {  // what finished after a cursor "<finished_at>:<run_index>"
      const std::string cursor = request.get_param_value("after");
      double after_s = 0;
      std::int64_t after_index = -1;
      if (!cursor.empty()) {
        const std::size_t colon = cursor.rfind(':');
        char* end = nullptr;
        after_s = colon == std::string::npos ? NAN : std::strtod(cursor.substr(0, colon).c_str(), &end);
        if (colon == std::string::npos || !std::isfinite(after_s) || end == nullptr || *end != '\0') {
          throw RequestError{400, fmt::format("'after' = '{}': expected the cursor of an earlier answer, '<finished_at>:<run_index>'",
                                              cursor.substr(0, 40))};
        }
        after_index = whole(cursor.substr(colon + 1), "the cursor's run index", -1, INT64_MAX);
      }
      page = db.runs_finished_after(id, after_s, after_index, limit);
      body["after"] = cursor;
      body["cursor"] = page.empty() ? json(cursor)
                                    : json(fmt::format("{:.17g}:{}", page.back().finished_at.value_or(0), page.back().run_index));
    } else {
      const std::int64_t offset = parameter(request, "offset", 0, 0, INT64_MAX);
      page = db.runs_page(id, offset, limit);
      body["offset"] = offset;
      body["next_offset"] = page.size() == static_cast<std::size_t>(limit) ? json(page.back().run_index + 1) : json(nullptr);
    }
    json runs = json::array();
    if (!page.empty()) {
      std::int64_t lowest = page.front().run_index, highest = lowest;
      for (const storage::RunRecord& run : page) lowest = std::min(lowest, run.run_index), highest = std::max(highest, run.run_index);
      const bool contiguous = highest - lowest < 2 * limit;
      storage::MetricTable metrics = contiguous ? db.metrics_of_runs(id, lowest, highest) : storage::MetricTable{};
      for (const storage::RunRecord& run : page) {
        if (!contiguous) {
          const storage::MetricTable one = db.metrics_of_runs(id, run.run_index, run.run_index);
          if (!one.empty()) metrics[run.run_index] = one.begin()->second;
        }
        const auto row = metrics.find(run.run_index);
        const std::map<std::string, std::optional<double>> none;
        runs.push_back(run_json(run, row == metrics.end() ? &none : &row->second));
      }
    }
    body["runs"] = runs;
    send_json(response, 200, body);
  }

  static std::string regression_page(const std::vector<storage::RegressionRecord>& list) {
    std::string rows;
    std::string strip;
    for (const storage::RegressionRecord& r : list) {
      const std::string state = r.verdict == "PASS" ? "pass" : r.verdict == "DIFF" ? "diff" : "fail";
      rows += fmt::format(
          "<tr><td>{}</td><td class=\"text\">{}</td><td class=\"text\">{}</td><td class=\"text\">{}</td>"
          "<td class=\"text verdict {}\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
          r.id, reports::html_escape(iso8601_utc(r.created_at)), reports::html_escape(r.suite_name),
          reports::html_escape(r.baseline_name), state, reports::html_escape(r.verdict), r.pass_count, r.diff_count, r.fail_count);
      strip = fmt::format("<span class=\"verdict {}\" title=\"regression {}: {}\">{}</span> ", state, r.id,
                          reports::html_escape(r.verdict), r.verdict == "PASS" ? "\u25cf" : "\u25a0") +
              strip;
    }
    const std::string headline =
        list.empty() ? "No regression run is stored in this results file (autogyro regress SUITE --db FILE stores one)."
                     : fmt::format("The latest regression run ({}, suite {}) says {}: {} PASS, {} DIFF, {} FAIL.",
                                   iso8601_utc(list.front().created_at), list.front().suite_name, list.front().verdict,
                                   list.front().pass_count, list.front().diff_count, list.front().fail_count);
    return reports::service_page_html(
        "Regression history",
        fmt::format("<section id=\"verdict\" class=\"verdict-block {}\">\n<h2>Verdict</h2>\n<p class=\"headline\">{}</p>\n"
                    "<p>Oldest to newest: {}</p>\n</section>\n<section>\n<h2>Every stored regression run, newest first</h2>\n"
                    "<div class=\"table-wrap\"><table><thead><tr><th>id</th><th class=\"text\">when (UTC)</th>"
                    "<th class=\"text\">suite</th><th class=\"text\">baseline</th><th class=\"text\">verdict</th><th>PASS</th>"
                    "<th>DIFF</th><th>FAIL</th></tr></thead>\n<tbody>\n{}</tbody></table></div>\n</section>\n",
                    list.empty() ? "info" : list.front().verdict == "PASS" ? "pass" : list.front().verdict == "DIFF" ? "warn" : "fail",
                    reports::html_escape(headline), strip, rows));
  }
};

ResultsService::ResultsService(ServiceOptions options) {
  if (!fs::is_regular_file(options.database_path)) {
    throw std::invalid_argument(fmt::format("--db: no results file at '{}'", options.database_path));
  }
  storage::ResultsReader check(options.database_path);  // an autogyro results file, or StorageError now
  if (!is_loopback_host(options.host) && options.token.empty()) {
    throw std::invalid_argument(fmt::format(
        "--listen {}: not a loopback address; serving beyond this machine needs a token (--token-file FILE), which every "
        "request must then carry (docs/service.md)",
        options.host));
  }
  if (options.allow_submit && options.token.empty()) {
    throw std::invalid_argument("--allow-submit needs --token-file FILE: writes carry the token (Authorization: Bearer TOKEN)");
  }
  impl_ = std::make_unique<Impl>(std::move(options));
  Impl& impl = *impl_;
  const int threads = std::max(1, impl.options.request_threads);
  impl.server.new_task_queue = [threads] { return new httplib::ThreadPool(static_cast<std::size_t>(threads)); };
  impl.server.set_payload_max_length(impl.options.max_body_bytes);
  impl.server.set_read_timeout(impl.options.request_timeout_s, 0);
  impl.server.set_write_timeout(impl.options.request_timeout_s, 0);
  // No keep-alive: a kept-alive connection holds one of the pool's threads while it idles (50
  // pollers would starve 8 threads); each answer closes its connection instead.
  impl.server.set_keep_alive_max_count(1);
  impl.server.set_default_headers({{"Content-Security-Policy", kSecurityPolicy},
                                   {"X-Content-Type-Options", "nosniff"},
                                   {"Referrer-Policy", "no-referrer"},
                                   {"X-Frame-Options", "DENY"}});
  impl.server.set_pre_routing_handler([&impl](const httplib::Request& request, httplib::Response& response) {
    if (!impl.reads_need_token() || impl.authorized(request)) return httplib::Server::HandlerResponse::Unhandled;
    if (request.path == "/" && request.has_param("token")) return httplib::Server::HandlerResponse::Unhandled;  // the login
    send_json(response, 401, {{"error", "this server needs its token: Authorization: Bearer TOKEN, or open /?token=TOKEN once"}});
    return httplib::Server::HandlerResponse::Handled;
  });
  impl.server.set_exception_handler([](const httplib::Request&, httplib::Response& response, std::exception_ptr) {
    send_json(response, 500, {{"error", "internal error"}});
  });
  impl.server.set_error_handler([](const httplib::Request& request, httplib::Response& response) {
    if (!response.body.empty()) return;
    const std::string message = response.status == 404   ? fmt::format("no such page or endpoint: {}", request.path.substr(0, 200))
                                : response.status == 413 ? "the request body is too large"
                                                         : fmt::format("HTTP {}", response.status);
    send_json(response, response.status, {{"error", message}});
  });
  impl.routes();
}

ResultsService::~ResultsService() { stop(); }

int ResultsService::bind() {
  Impl& impl = *impl_;
  const std::string host = impl.options.host == "localhost" ? "127.0.0.1" : impl.options.host;
  if (impl.options.port == 0) {
    const int port = impl.server.bind_to_any_port(host);
    if (port < 0) throw std::runtime_error(fmt::format("cannot listen on {}: no free port", host));
    return port;
  }
  if (!impl.server.bind_to_port(host, impl.options.port)) {
    throw std::runtime_error(fmt::format("cannot listen on {}:{} (in use, or not an address of this machine)", host, impl.options.port));
  }
  return impl.options.port;
}

void ResultsService::run() { impl_->server.listen_after_bind(); }

void ResultsService::stop() {
  if (impl_) impl_->server.stop();
}

}  // namespace autogyro::jobs

#include "batch/wire_format.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace autogyro::batch::wire {
namespace {

std::uint64_t bits(double value) { return std::bit_cast<std::uint64_t>(value); }

storage::RunResultRecord sample_record() {
  storage::RunResultRecord record;
  record.job_id = 12;
  record.run_index = 345;
  record.worker_id = "host:1:abcdef01";
  record.attempt = 2;
  record.failed = true;
  record.failure_reason = "ground strike at t = 12.5 s, \"quoted\"\nsecond line";
  record.metrics = {{"tension_max_n", 805.123456789012345}, {"not_finite", NAN}, {"minus_zero", -0.0},
                    {"tiny", std::numeric_limits<double>::denorm_min()}, {"inf", -INFINITY}};
  storage::SeriesRecord series{"z_m", "m", 0.0, 5.0, {}};
  for (int k = 0; k < 100; ++k) series.samples.push_back(std::sin(0.1 * k) * 1e3 + 1.0 / 3.0);
  series.samples.push_back(std::bit_cast<double>(0x7FF8DEADBEEF0001ULL));  // a NaN with a payload
  record.series.push_back(series);
  record.series.push_back({"empty", "", 1.5, 0.25, {}});
  record.solver_json = "{\"steps\":12001}";
  record.wall_time_s = 0.123;
  return record;
}

TEST(WireFormat, ResultsRoundTripBitForBit) {
  const storage::RunResultRecord record = sample_record();
  const storage::RunResultRecord back = decode_result(encode_result(record));
  EXPECT_EQ(back.job_id, record.job_id);
  EXPECT_EQ(back.run_index, record.run_index);
  EXPECT_EQ(back.worker_id, record.worker_id);
  EXPECT_EQ(back.attempt, record.attempt);
  EXPECT_EQ(back.failed, record.failed);
  EXPECT_EQ(back.failure_reason, record.failure_reason);
  EXPECT_EQ(back.solver_json, record.solver_json);
  EXPECT_EQ(bits(back.wall_time_s), bits(record.wall_time_s));
  ASSERT_EQ(back.metrics.size(), record.metrics.size());
  for (std::size_t k = 0; k < record.metrics.size(); ++k) {
    EXPECT_EQ(back.metrics[k].name, record.metrics[k].name);
    EXPECT_EQ(bits(back.metrics[k].value), bits(record.metrics[k].value)) << record.metrics[k].name;
  }
  ASSERT_EQ(back.series.size(), record.series.size());
  for (std::size_t c = 0; c < record.series.size(); ++c) {
    EXPECT_EQ(back.series[c].channel, record.series[c].channel);
    EXPECT_EQ(back.series[c].unit, record.series[c].unit);
    EXPECT_EQ(bits(back.series[c].t0_s), bits(record.series[c].t0_s));
    EXPECT_EQ(bits(back.series[c].dt_s), bits(record.series[c].dt_s));
    ASSERT_EQ(back.series[c].samples.size(), record.series[c].samples.size());
    for (std::size_t k = 0; k < record.series[c].samples.size(); ++k) {
      EXPECT_EQ(bits(back.series[c].samples[k]), bits(record.series[c].samples[k])) << k;
    }
  }
}

TEST(WireFormat, WorkItemsRoundTrip) {
  std::vector<WorkItem> items(3);
  for (std::size_t k = 0; k < items.size(); ++k) {
    items[k].claim.job_id = 4;
    items[k].claim.run_index = static_cast<std::int64_t>(k);
    items[k].claim.seed = 0xFFFFFFFFFFFFFFF0ULL + k;  // above INT64_MAX
    items[k].claim.worker_id = std::string(1, 'w');
    items[k].claim.parameters_json = std::string("{\"model.chord_m\":0.06");
    items[k].claim.parameters_json += std::to_string(k);
    items[k].claim.parameters_json += "}";
    items[k].claim.attempt = 1;
    items[k].claim.lease_expires_at = 1.7e9 + 0.5;
  }
  items[0].spec_text = "[job]\nruns = 3\n";
  const std::vector<WorkItem> back = decode_work(encode_work(items));
  ASSERT_EQ(back.size(), items.size());
  for (std::size_t k = 0; k < items.size(); ++k) {
    EXPECT_EQ(back[k].claim.job_id, items[k].claim.job_id);
    EXPECT_EQ(back[k].claim.run_index, items[k].claim.run_index);
    EXPECT_EQ(back[k].claim.seed, items[k].claim.seed);
    EXPECT_EQ(back[k].claim.parameters_json, items[k].claim.parameters_json);
    EXPECT_EQ(back[k].claim.worker_id, items[k].claim.worker_id);
    EXPECT_EQ(back[k].claim.attempt, items[k].claim.attempt);
    EXPECT_EQ(back[k].claim.lease_expires_at, items[k].claim.lease_expires_at);
    EXPECT_EQ(back[k].spec_text, items[k].spec_text);
  }
  EXPECT_TRUE(decode_work(encode_work({})).empty());
}

TEST(WireFormat, MalformedMessagesAreRefused) {
  const std::string good = encode_result(sample_record());
  EXPECT_THROW(decode_result(""), std::runtime_error);
  EXPECT_THROW(decode_result(good.substr(0, good.size() - 1)), std::runtime_error);
  EXPECT_THROW(decode_result(good + "x"), std::runtime_error);
  EXPECT_THROW(decode_work(good), std::runtime_error);  // a result is not a work message
  std::string huge_count = encode_work({});
  huge_count[2] = '\xFF';  // element count 255 with no elements
  EXPECT_THROW(decode_work(huge_count), std::runtime_error);
  try {
    decode_result(good.substr(0, 10));
    FAIL() << "expected an error";
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("malformed result message"), std::string::npos) << error.what();
  }
}

TEST(WireFormat, CampaignFlightsRoundTripBitForBit) {
  FlightWork work;
  work.batch = 41;
  work.point = {-0.0003, -0.0, std::bit_cast<double>(0x3F847AE147AE147BULL), std::numeric_limits<double>::denorm_min()};
  work.flights = {{0, 0xFFFFFFFFFFFFFFFFULL}, {7, 12345}};
  const FlightWork work_back = decode_flight_work(encode_flight_work(work));
  EXPECT_EQ(work_back.batch, 41u);
  ASSERT_EQ(work_back.point.size(), work.point.size());
  for (std::size_t k = 0; k < work.point.size(); ++k) EXPECT_EQ(bits(work_back.point[k]), bits(work.point[k])) << k;
  EXPECT_EQ(work_back.flights, work.flights);

  FlightReport report;
  report.batch = 41;
  report.capacity = 3;
  FlightOutcome crashed;
  crashed.completed = false;
  crashed.failed = true;
  crashed.failure_reason = "ground strike at 12 s";
  crashed.metrics = {{"altitude_deficit_mean_m", std::bit_cast<double>(0x7FF8DEADBEEF0001ULL)}, {"tension_max_n", 1234.5678901234567}};
  crashed.wall_time_s = 0.25;
  FlightOutcome flown;
  flown.completed = true;
  flown.metrics = {{"mu_min", -0.0}};
  report.results = {{2, crashed}, {0, flown}};
  const FlightReport back = decode_flight_report(encode_flight_report(report));
  EXPECT_EQ(back.batch, 41u);
  EXPECT_EQ(back.capacity, 3);
  ASSERT_EQ(back.results.size(), 2u);
  EXPECT_EQ(back.results[0].first, 2u);
  EXPECT_FALSE(back.results[0].second.completed);
  EXPECT_TRUE(back.results[0].second.failed);
  EXPECT_EQ(back.results[0].second.failure_reason, "ground strike at 12 s");
  EXPECT_EQ(back.results[0].second.wall_time_s, 0.25);
  EXPECT_EQ(bits(back.results[0].second.metrics.at("altitude_deficit_mean_m")), 0x7FF8DEADBEEF0001ULL);
  EXPECT_EQ(back.results[0].second.metrics.at("tension_max_n"), 1234.5678901234567);
  EXPECT_TRUE(back.results[1].second.completed);
  EXPECT_EQ(bits(back.results[1].second.metrics.at("mu_min")), bits(-0.0));

  const std::string good = encode_flight_report(report);
  EXPECT_THROW(decode_flight_report(good.substr(0, good.size() - 1)), std::runtime_error);
  EXPECT_THROW(decode_flight_work(good), std::runtime_error);  // a report is not work
  EXPECT_THROW(decode_flight_report(encode_flight_work(work)), std::runtime_error);
  EXPECT_TRUE(decode_flight_report(encode_flight_report({})).results.empty());
}

}  // namespace
}  // namespace autogyro::batch::wire

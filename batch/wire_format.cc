#include "batch/wire_format.h"

#include <bit>
#include <cstdint>
#include <stdexcept>

namespace autogyro::batch::wire {
namespace {

constexpr unsigned char kVersion = 1;
constexpr unsigned char kWorkTag = 'W';
constexpr unsigned char kResultTag = 'R';
constexpr unsigned char kFlightWorkTag = 'F';
constexpr unsigned char kFlightReportTag = 'P';

class Writer {
 public:
  Writer(unsigned char tag) {
    bytes_.push_back(static_cast<char>(tag));
    bytes_.push_back(static_cast<char>(kVersion));
  }
  void u64(std::uint64_t value) {
    for (int k = 0; k < 8; ++k) bytes_.push_back(static_cast<char>((value >> (8 * k)) & 0xFF));
  }
  void i64(std::int64_t value) { u64(static_cast<std::uint64_t>(value)); }
  void f64(double value) { u64(std::bit_cast<std::uint64_t>(value)); }
  void boolean(bool value) { bytes_.push_back(value ? 1 : 0); }
  void text(const std::string& value) {
    u64(value.size());
    bytes_ += value;
  }
  std::string take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

class Reader {
 public:
  Reader(std::string_view bytes, unsigned char tag, const char* kind) : bytes_(bytes), kind_(kind) {
    if (bytes_.size() < 2 || static_cast<unsigned char>(bytes_[0]) != tag) fail("wrong message tag");
    if (static_cast<unsigned char>(bytes_[1]) != kVersion) fail("unknown format version");
    position_ = 2;
  }
  std::uint64_t u64() {
    need(8);
    std::uint64_t value = 0;
    for (int k = 0; k < 8; ++k) value |= std::uint64_t{static_cast<unsigned char>(bytes_[position_ + k])} << (8 * k);
    position_ += 8;
    return value;
  }
  std::int64_t i64() { return static_cast<std::int64_t>(u64()); }
  double f64() { return std::bit_cast<double>(u64()); }
  bool boolean() {
    need(1);
    const unsigned char value = static_cast<unsigned char>(bytes_[position_++]);
    if (value > 1) fail("bad boolean");
    return value == 1;
  }
  std::string text() {
    const std::uint64_t size = count(1);
    std::string value(bytes_.substr(position_, size));
    position_ += size;
    return value;
  }
  // A length prefix, checked against the bytes left (each element takes at least `element_bytes`).
  std::uint64_t count(std::uint64_t element_bytes) {
    const std::uint64_t value = u64();
    if (value > (bytes_.size() - position_) / element_bytes) fail("length beyond the message");
    return value;
  }
  void finish() {
    if (position_ != bytes_.size()) fail("trailing bytes");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(std::string("malformed ") + kind_ + " message (" + std::to_string(bytes_.size()) +
                             " bytes): " + what);
  }

 private:
  void need(std::size_t size) {
    if (bytes_.size() - position_ < size) fail("truncated");
  }
  std::string_view bytes_;
  const char* kind_;
  std::size_t position_ = 0;
};

}  // namespace

std::string encode_work(const std::vector<WorkItem>& items) {
  Writer out(kWorkTag);
  out.u64(items.size());
  for (const WorkItem& item : items) {
    const storage::ClaimedRun& claim = item.claim;
    out.i64(claim.job_id);
    out.i64(claim.run_index);
    out.u64(claim.seed);
    out.text(claim.parameters_json);
    out.text(claim.worker_id);
    out.i64(claim.attempt);
    out.f64(claim.lease_expires_at);
    out.text(item.spec_text);
  }
  return out.take();
}

std::vector<WorkItem> decode_work(std::string_view bytes) {
  Reader in(bytes, kWorkTag, "work");
  std::vector<WorkItem> items(in.count(8 * 8));
  for (WorkItem& item : items) {
    storage::ClaimedRun& claim = item.claim;
    claim.job_id = in.i64();
    claim.run_index = in.i64();
    claim.seed = in.u64();
    claim.parameters_json = in.text();
    claim.worker_id = in.text();
    claim.attempt = in.i64();
    claim.lease_expires_at = in.f64();
    item.spec_text = in.text();
  }
  in.finish();
  return items;
}

std::string encode_result(const storage::RunResultRecord& record) {
  Writer out(kResultTag);
  out.i64(record.job_id);
  out.i64(record.run_index);
  out.text(record.worker_id);
  out.i64(record.attempt);
  out.boolean(record.failed);
  out.text(record.failure_reason);
  out.u64(record.metrics.size());
  for (const storage::Metric& metric : record.metrics) {
    out.text(metric.name);
    out.f64(metric.value);
  }
  out.u64(record.series.size());
  for (const storage::SeriesRecord& series : record.series) {
    out.text(series.channel);
    out.text(series.unit);
    out.f64(series.t0_s);
    out.f64(series.dt_s);
    out.u64(series.samples.size());
    for (double sample : series.samples) out.f64(sample);
  }
  out.text(record.solver_json);
  out.f64(record.wall_time_s);
  return out.take();
}

storage::RunResultRecord decode_result(std::string_view bytes) {
  Reader in(bytes, kResultTag, "result");
  storage::RunResultRecord record;
  record.job_id = in.i64();
  record.run_index = in.i64();
  record.worker_id = in.text();
  record.attempt = in.i64();
  record.failed = in.boolean();
  record.failure_reason = in.text();
  record.metrics.resize(in.count(16));
  for (storage::Metric& metric : record.metrics) {
    metric.name = in.text();
    metric.value = in.f64();
  }
  record.series.resize(in.count(40));
  for (storage::SeriesRecord& series : record.series) {
    series.channel = in.text();
    series.unit = in.text();
    series.t0_s = in.f64();
    series.dt_s = in.f64();
    series.samples.resize(in.count(8));
    for (double& sample : series.samples) sample = in.f64();
  }
  record.solver_json = in.text();
  record.wall_time_s = in.f64();
  in.finish();
  return record;
}

std::string encode_flight_work(const FlightWork& work) {
  Writer out(kFlightWorkTag);
  out.u64(work.batch);
  out.u64(work.point.size());
  for (double value : work.point) out.f64(value);
  out.u64(work.flights.size());
  for (const auto& [slot, seed] : work.flights) {
    out.u64(slot);
    out.u64(seed);
  }
  return out.take();
}

FlightWork decode_flight_work(std::string_view bytes) {
  Reader in(bytes, kFlightWorkTag, "flight work");
  FlightWork work;
  work.batch = in.u64();
  work.point.resize(in.count(8));
  for (double& value : work.point) value = in.f64();
  work.flights.resize(in.count(16));
  for (auto& [slot, seed] : work.flights) {
    slot = in.u64();
    seed = in.u64();
  }
  in.finish();
  return work;
}

std::string encode_flight_report(const FlightReport& report) {
  Writer out(kFlightReportTag);
  out.u64(report.batch);
  out.i64(report.capacity);
  out.u64(report.results.size());
  for (const auto& [slot, flight] : report.results) {
    out.u64(slot);
    out.boolean(flight.completed);
    out.boolean(flight.failed);
    out.text(flight.failure_reason);
    out.f64(flight.wall_time_s);
    out.u64(flight.metrics.size());
    for (const auto& [name, value] : flight.metrics) {
      out.text(name);
      out.f64(value);
    }
  }
  return out.take();
}

FlightReport decode_flight_report(std::string_view bytes) {
  Reader in(bytes, kFlightReportTag, "flight report");
  FlightReport report;
  report.batch = in.u64();
  report.capacity = in.i64();
  report.results.resize(in.count(8 + 2 + 8 + 8 + 8));
  for (auto& [slot, flight] : report.results) {
    slot = in.u64();
    flight.completed = in.boolean();
    flight.failed = in.boolean();
    flight.failure_reason = in.text();
    flight.wall_time_s = in.f64();
    const std::uint64_t metrics = in.count(16);
    for (std::uint64_t k = 0; k < metrics; ++k) {
      std::string name = in.text();
      flight.metrics[name] = in.f64();
    }
  }
  in.finish();
  return report;
}

}  // namespace autogyro::batch::wire

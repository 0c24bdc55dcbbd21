// The messages between MPI ranks (batch/mpi_worker.h, batch/mpi_flight_runner.h): work items from
// rank 0 to the computing ranks, results back. A compact binary encoding: integers as little-endian 64-bit words, doubles
// as the little-endian bytes of their IEEE-754 bit pattern (so every value, NaN payloads and
// signed zeros included, arrives bit for bit), strings and arrays as a 64-bit length and their
// bytes. Each message starts with a tag byte and a format version byte.
//
// Errors: decode_*() throw std::runtime_error naming the message kind for bytes that are not a
// well-formed message of that kind (truncated, wrong tag or version, trailing bytes).
//
// Thread safety: pure functions.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "batch/flight_runner.h"
#include "storage/results_store.h"

namespace autogyro::batch::wire {

// A claimed run for another rank. spec_text is the job's spec (TOML) the first time a rank is
// sent a run of that job, "" afterwards (the rank keeps the prepared job by job id).
struct WorkItem {
  storage::ClaimedRun claim;
  std::string spec_text;
};

std::string encode_work(const std::vector<WorkItem>& items);
std::vector<WorkItem> decode_work(std::string_view bytes);

std::string encode_result(const storage::RunResultRecord& record);
storage::RunResultRecord decode_result(std::string_view bytes);

// Campaign flights (`autogyro tune --mpi`, batch/mpi_flight_runner.h). Every rank parsed the same
// campaign spec, so a flight is its point (the gains, bit for bit) and its seed; `slot` is the
// seed's position in the evaluation's seed set and `batch` the evaluation's serial number.
struct FlightWork {
  std::uint64_t batch = 0;
  std::vector<double> point;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> flights;  // (slot, seed)
};
// From a rank to rank 0: the outcomes of its last work (none in its first report) and how many
// flights it takes next.
struct FlightReport {
  std::uint64_t batch = 0;
  std::int64_t capacity = 1;
  std::vector<std::pair<std::uint64_t, FlightOutcome>> results;  // (slot, outcome)
};

std::string encode_flight_work(const FlightWork& work);
FlightWork decode_flight_work(std::string_view bytes);
std::string encode_flight_report(const FlightReport& report);
FlightReport decode_flight_report(std::string_view bytes);

}  // namespace autogyro::batch::wire

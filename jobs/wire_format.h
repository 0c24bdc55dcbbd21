// The messages between MPI ranks (jobs/mpi_worker.h): work items from rank 0 to the computing
// ranks, results back. A compact binary encoding: integers as little-endian 64-bit words, doubles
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

#include "storage/results_store.h"

namespace autogyro::jobs::wire {

// A claimed run for another rank. spec_text is the job's spec (TOML) the first time a rank is
// sent a run of that job, "" afterwards (the rank keeps the parsed spec by job id).
struct WorkItem {
  storage::ClaimedRun claim;
  std::string spec_text;
};

std::string encode_work(const std::vector<WorkItem>& items);
std::vector<WorkItem> decode_work(std::string_view bytes);

std::string encode_result(const storage::RunResultRecord& record);
storage::RunResultRecord decode_result(std::string_view bytes);

}  // namespace autogyro::jobs::wire

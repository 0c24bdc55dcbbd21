// What the two MPI farms share (batch/mpi_worker.h: `autogyro worker --mpi`; batch/mpi_flight_runner.h:
// `autogyro tune --mpi`): MPI's initialisation and finalisation, the start-up handshake, byte
// messages, waiting for a message without a busy receive, and the message tags of both protocols
// (one table, so that they cannot collide). The message contents are batch/wire_format.h.
//
// MPI is initialised with MPI_Init_thread(MPI_THREAD_FUNNELED): only each rank's main thread calls
// MPI (the OpenMP threads and rank 0's local flight threads never do). The binary calls MPI_Init
// only for --mpi.
//
// Errors: MpiSession throws std::logic_error when MPI is already initialised and
// std::runtime_error when MPI_Init_thread fails or the library does not provide
// MPI_THREAD_FUNNELED (MPI is then finalised again). send_bytes() throws std::runtime_error for a
// message larger than INT_MAX bytes.
//
// Thread safety: every function here is called from a rank's main thread only.
#pragma once

#include <mpi.h>

#include <chrono>
#include <exception>
#include <optional>
#include <string>

namespace autogyro::batch::mpi {

// Message tags. The worker: a request carries one int64 (how many runs the rank takes); stop
// carries nothing.
inline constexpr int kRequestTag = 1;
inline constexpr int kWorkTag = 2;
inline constexpr int kResultTag = 3;
inline constexpr int kStopTag = 4;
// Campaign flights: a report (outcomes + capacity) from a rank, flights for it, stop.
inline constexpr int kFlightReportTag = 21;
inline constexpr int kFlightsTag = 22;
inline constexpr int kFlightStopTag = 23;

// The sleep between probes while waiting for a message.
inline constexpr auto kIdleSleep = std::chrono::milliseconds(1);

// MPI for the lifetime of the object: MPI_Init_thread(MPI_THREAD_FUNNELED) in the constructor,
// MPI_Finalize (unless already finalised) in the destructor. `caller` names the function in the
// "already initialised" message.
class MpiSession {
 public:
  explicit MpiSession(const char* caller);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0;
  int size_ = 1;
};

// The start-up handshake (collective over MPI_COMM_WORLD): rank 0 passes the error of its
// start-up (null: it succeeded) and every rank learns whether it succeeded. On failure rank 0
// rethrows `rank0_error` and every other rank throws std::runtime_error(other_ranks_message).
void share_startup(const std::exception_ptr& rank0_error, const std::string& other_ranks_message);

// The next message from `source` (MPI_Iprobe and kIdleSleep sleeps, not a busy-waiting receive),
// or nullopt when none is waiting and `wait` is false.
std::optional<MPI_Status> next_message(int source, bool wait);

// Receives the message `status` announced, as bytes.
std::string receive_bytes(const MPI_Status& status);

// Sends `bytes` to `destination` with `tag` (blocking MPI_Send).
void send_bytes(const std::string& bytes, int destination, int tag);

}  // namespace autogyro::batch::mpi

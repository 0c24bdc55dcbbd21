#include "batch/mpi_session.h"

#include <fmt/format.h>

#include <limits>
#include <stdexcept>
#include <thread>

namespace autogyro::batch::mpi {
namespace {

void finalize_unless_finalized() {
  int finalized = 0;
  MPI_Finalized(&finalized);
  if (finalized == 0) MPI_Finalize();
}

}  // namespace

MpiSession::MpiSession(const char* caller) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized != 0) throw std::logic_error(std::string(caller) + ": MPI is already initialised");
  int provided = 0;
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
    throw std::runtime_error("--mpi: MPI_Init_thread failed");
  }
  if (provided < MPI_THREAD_FUNNELED) {
    finalize_unless_finalized();
    throw std::runtime_error("--mpi: this MPI library does not provide MPI_THREAD_FUNNELED");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

MpiSession::~MpiSession() { finalize_unless_finalized(); }

void share_startup(const std::exception_ptr& rank0_error, const std::string& other_ranks_message) {
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  int ready = rank0_error ? 0 : 1;
  MPI_Bcast(&ready, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (ready == 0) {
    if (rank == 0) std::rethrow_exception(rank0_error);
    throw std::runtime_error(other_ranks_message);
  }
}

std::optional<MPI_Status> next_message(int source, bool wait) {
  for (;;) {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
    if (flag != 0) return status;
    if (!wait) return std::nullopt;
    std::this_thread::sleep_for(kIdleSleep);
  }
}

std::string receive_bytes(const MPI_Status& status) {
  int size = 0;
  MPI_Get_count(&status, MPI_BYTE, &size);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  MPI_Recv(bytes.data(), size, MPI_BYTE, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return bytes;
}

void send_bytes(const std::string& bytes, int destination, int tag) {
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::runtime_error(fmt::format("MPI message of {} bytes is too large", bytes.size()));
  }
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, destination, tag, MPI_COMM_WORLD);
}

}  // namespace autogyro::batch::mpi

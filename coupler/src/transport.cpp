#include "mlfb/coupler/transport.hpp"

#include <malloc.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <thread>

#include <fmt/format.h>

namespace mlfb::coupler {

namespace {

/// Per-thread send and receive buffers of the transport. They only grow, so a stream of large
/// messages reuses the same (already mapped) pages instead of allocating fresh ones per message.
std::vector<std::uint8_t>& send_buffer() {
  thread_local std::vector<std::uint8_t> buf;
  return buf;
}
std::vector<std::uint8_t>& recv_buffer() {
  thread_local std::vector<std::uint8_t> buf;
  return buf;
}

}  // namespace

namespace {

// The processes of a campaign job stop as soon as their launcher (mpirun, or the batch system's step
// daemon) is gone: Open MPI starts the ranks in process groups of their own, so after a kill -9 of
// mpirun they would otherwise go on for seconds, the hub journaling results of a job nobody watches.
// What is journaled is durable, so stopping at once loses nothing; `mlfb campaign resume` continues.
void stop_when_launcher_dies() {
  const pid_t launcher = getppid();
  std::thread([launcher] {
    while (getppid() == launcher) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    std::fprintf(stderr, "mlfb: the launcher of this campaign job (pid %ld) is gone; stopping\n",
                 static_cast<long>(launcher));
    std::_Exit(137);
  }).detach();
}

}  // namespace

Role init_mpi(int* argc, char*** argv) {
  stop_when_launcher_dies();
  // Large messages: glibc serves blocks above its mmap threshold (128 KiB to start with) by mmap and
  // gives them back by munmap, and trims the top of the heap on free. Every large message then lands
  // in freshly mapped pages, whose first touch is one page fault per 4 KiB; in a virtual machine that
  // fault costs tens of microseconds (measured: 8 MiB round trip 875 ms with the defaults, 41 ms with
  // the two settings below; docs/benchmarks.md). Blocks up to 32 MiB (glibc's largest threshold) come
  // from the heap and freed memory stays mapped for the next message.
  mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) {
    int provided = 0;
    MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  }
  Role r;
  MPI_Comm_rank(MPI_COMM_WORLD, &r.world_rank);
  MPI_Comm_size(MPI_COMM_WORLD, &r.world_size);
  int* appnum = nullptr;
  int found = 0;
  MPI_Comm_get_attr(MPI_COMM_WORLD, MPI_APPNUM, &appnum, &found);
  r.appnum = (found && appnum) ? *appnum : 0;
  MPI_Comm_split(MPI_COMM_WORLD, r.appnum, r.world_rank, &r.program_comm);
  return r;
}

void send_bytes(const std::vector<std::uint8_t>& bytes, MsgType type, int dest, MPI_Comm comm) {
  if (bytes.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
    throw std::runtime_error(fmt::format("message of {} bytes is too large for one MPI send", bytes.size()));
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, static_cast<int>(type), comm);
}

void send(const Message& m, int dest, MPI_Comm comm) {
  std::vector<std::uint8_t>& buf = send_buffer();
  encode(m, buf);
  send_bytes(buf, m.type, dest, comm);
}

namespace {
Message receive_probed(const MPI_Status& st, int* from, MPI_Comm comm) {
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  std::vector<std::uint8_t>& buf = recv_buffer();
  if (buf.size() < static_cast<std::size_t>(count)) buf.resize(static_cast<std::size_t>(count));
  MPI_Recv(buf.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, comm, MPI_STATUS_IGNORE);
  if (from) *from = st.MPI_SOURCE;
  return decode(buf.data(), static_cast<std::size_t>(count));
}
}  // namespace

Message recv(int source, int* from, MPI_Comm comm) {
  MPI_Status st;
  MPI_Probe(source, MPI_ANY_TAG, comm, &st);
  return receive_probed(st, from, comm);
}

bool try_recv(Message& m, int* from, MPI_Comm comm) {
  int flag = 0;
  MPI_Status st;
  MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, comm, &flag, &st);
  if (!flag) return false;
  m = receive_probed(st, from, comm);
  return true;
}

}  // namespace mlfb::coupler

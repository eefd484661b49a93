// Coupler benchmarks, run as the first program of an MPMD job with mlfb-hcs workers:
//   mpirun -n 1 bench_coupler --pingpong : -n 1 mlfb-hcs --worker
//   mpirun -n 1 bench_coupler --tasks 1000 --dir DIR : -n 2 mlfb-hcs --worker
// Prints one JSON object. The baseline of --pingpong is a plain MPI byte ping-pong with the same
// worker in the same job; --tasks reports the hub's wall time per task minus the model's own time.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "mlfb/coupler/hub.hpp"
#include "mlfb/coupler/transport.hpp"
#include "mlfb/version.hpp"

using namespace mlfb::coupler;
namespace fs = std::filesystem;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Welcomes every worker; a refused worker leaves the job, so the benchmark stops (MPI_Abort in
// main) instead of waiting for echoes that never come.
void handshake_all(const Role& role) {
  std::string refused;
  for (int i = 1; i < role.world_size; ++i) {
    int from = 0;
    Message hello = recv(MPI_ANY_SOURCE, &from);
    const std::optional<std::string> why = hello.type != MsgType::kHello
                                               ? std::optional<std::string>("expected a hello message first")
                                               : check_hello(hello.header, mlfb::kCodeVersion);
    Message reply{why ? MsgType::kRefuse : MsgType::kWelcome, Json::object(), {}};
    if (why) {
      reply.header["reason"] = *why;
      refused += "rank " + std::to_string(from) + ": " + *why + "; ";
    }
    send(reply, from);
  }
  if (!refused.empty()) throw std::runtime_error("worker refused: " + refused);
}

Json pingpong(const Role& role) {
  handshake_all(role);
  Json rows = Json::array();
  for (std::size_t n_doubles : {1ul, 16ul, 256ul, 4096ul, 65536ul, 1048576ul}) {
    Message m{MsgType::kEcho, {{"key", "bench"}, {"step", 1}}, {}};
    m.records.push_back(
        Record{"values", "1", {n_doubles}, std::vector<double>(n_doubles, 1.25), {{"from", "bench"}}});
    const std::vector<std::uint8_t> raw = encode(m);
    const int reps = n_doubles >= 65536 ? 50 : 2000;
    // Plain MPI: the same number of bytes, no encoding.
    std::vector<std::uint8_t> back(raw.size());
    for (int warm = 0; warm < 10; ++warm) {
      MPI_Send(raw.data(), static_cast<int>(raw.size()), MPI_BYTE, 1, static_cast<int>(MsgType::kRawEcho),
               MPI_COMM_WORLD);
      MPI_Recv(back.data(), static_cast<int>(back.size()), MPI_BYTE, 1, MPI_ANY_TAG, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
    }
    double t0 = now();
    for (int r = 0; r < reps; ++r) {
      MPI_Send(raw.data(), static_cast<int>(raw.size()), MPI_BYTE, 1, static_cast<int>(MsgType::kRawEcho),
               MPI_COMM_WORLD);
      MPI_Recv(back.data(), static_cast<int>(back.size()), MPI_BYTE, 1, MPI_ANY_TAG, MPI_COMM_WORLD,
               MPI_STATUS_IGNORE);
    }
    const double plain = (now() - t0) / reps;
    // Coupler: encode, send, the worker decodes and re-encodes, receive, decode.
    for (int warm = 0; warm < 10; ++warm) {
      send(m, 1);
      recv(1);
    }
    t0 = now();
    for (int r = 0; r < reps; ++r) {
      send(m, 1);
      Message e = recv(1);
      if (e.records.at(0).values.size() != n_doubles) throw std::runtime_error("echo lost values");
    }
    const double coupler = (now() - t0) / reps;
    rows.push_back({{"payload_bytes", n_doubles * 8},
                    {"message_bytes", raw.size()},
                    {"plain_mpi_round_trip_us", plain * 1e6},
                    {"coupler_round_trip_us", coupler * 1e6},
                    {"ratio", coupler / plain},
                    {"plain_mpi_bandwidth_MBps", 2.0 * static_cast<double>(raw.size()) / plain / 1e6},
                    {"coupler_bandwidth_MBps", 2.0 * static_cast<double>(raw.size()) / coupler / 1e6}});
  }
  for (int i = 1; i < role.world_size; ++i) send(Message{MsgType::kStop, Json::object(), {}}, i);
  return {{"benchmark", "pingpong"}, {"rows", rows}};
}

Json tasks(const Role& role, int n, const fs::path& dir) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  Journal journal(dir / "journal.jsonl");
  Hub hub(dir, mlfb::kCodeVersion, journal, {});
  double wall = 0.0, model_s = 0.0;
  HubStats stats;
  hub.serve(role, [&](Hub& h) {
    std::vector<TaskRequest> rq;
    for (int i = 0; i < n; ++i) {
      TaskRequest r;
      r.stage = "bench";
      r.label = std::to_string(i);
      r.model = "hcs";
      // A short cooling run (a few CVODE steps): the hub's overhead dominates.
      r.scene = {{"e", 0.5 + 0.4 * i / n}, {"t_end_star", 1.0}, {"n_out", 2}};
      r.seed = static_cast<std::uint64_t>(i);
      rq.push_back(r);
    }
    const double t0 = now();
    h.run_tasks(rq);
    wall = now() - t0;
  });
  stats = hub.stats();
  for (const auto& r : Journal::read(dir / "journal.jsonl"))
    if (r.value("event", std::string()) == "result") model_s += r.value("wall_s", 0.0);
  const int workers = role.world_size - 1;
  return {{"benchmark", "tasks"},
          {"tasks", n},
          {"workers", workers},
          {"wall_s", wall},
          {"model_time_s", model_s},
          {"wall_per_task_ms", 1e3 * wall / n},
          {"overhead_per_task_ms", 1e3 * (wall - model_s / workers) / n},
          {"dispatched", stats.dispatched}};
}

}  // namespace

int main(int argc, char** argv) {
  Role role = init_mpi(&argc, &argv);
  Json out;
  try {
    std::string mode = argc > 1 ? argv[1] : "--pingpong";
    if (mode == "--pingpong") {
      out = pingpong(role);
    } else if (mode == "--tasks") {
      const int n = argc > 2 ? std::stoi(argv[2]) : 1000;
      const fs::path dir = argc > 4 ? fs::path(argv[4]) : fs::temp_directory_path() / "mlfb_bench_tasks";
      out = tasks(role, n, dir);
    }
    std::cout << out.dump(2) << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "bench_coupler: " << e.what() << "\n";
    MPI_Abort(MPI_COMM_WORLD, 1);
  }
  MPI_Finalize();
  return 0;
}

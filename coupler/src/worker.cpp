#include "mlfb/coupler/worker.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <iostream>
#include <thread>

#include "mlfb/core/error.hpp"
#include "mlfb/coupler/transport.hpp"
#include "mlfb/version.hpp"

namespace mlfb::coupler {

void TaskContext::progress(double fraction) {
  if (!sink_) return;
  const auto now = std::chrono::steady_clock::now();
  if (fraction < 1.0 && now - last_ < std::chrono::milliseconds(200)) return;
  last_ = now;
  sink_(fraction);
}

bool is_worker_invocation(int argc, char** argv) {
  for (int i = 1; i < argc; ++i)
    if (std::strcmp(argv[i], "--worker") == 0) return true;
  return false;
}

namespace {

std::string error_kind(const WorkerModel& model, const std::exception& e) {
  if (model.is_time_limit(e)) return "time_limit";
  if (dynamic_cast<const InputError*>(&e)) return "input";
  if (dynamic_cast<const NumericalError*>(&e)) return "numerical";
  return "exception";
}

/// Waits for the hub's next message. MPI_Probe would busy-wait inside Open MPI for the whole time the
/// worker is idle, taking a core from the models of the other workers on a full machine. This polls
/// for 2 ms (the next task, or the next part of a large transfer, follows within that time; a
/// rendezvous transfer only progresses while the worker is inside MPI), then sleeps between polls with
/// a pause growing from 20 us to 1 ms.
void wait_for_message(MPI_Status& st) {
  using clock = std::chrono::steady_clock;
  using std::chrono::microseconds;
  const auto spin_until = clock::now() + std::chrono::milliseconds(2);
  microseconds pause{20};
  while (true) {
    int flag = 0;
    MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (flag) return;
    if (clock::now() < spin_until) continue;
    std::this_thread::sleep_for(pause);
    pause = std::min(2 * pause, microseconds{1000});
  }
}

}  // namespace

int worker_main(const WorkerModel& model, int argc, char** argv) {
  std::string version = kCodeVersion;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--announce-version") == 0) version = argv[i + 1];
  Role role = init_mpi(&argc, &argv);
  MLFB_CHECK(role.appnum != 0 && role.world_rank != 0,
             "{} --worker must run as a later program of an MPMD job whose first program is the hub",
             model.name);

  Message hello{MsgType::kHello, Json::object(), {}};
  hello.header["protocol"] = kProtocolVersion;
  hello.header["code_version"] = version;
  hello.header["model"] = model.name;
  hello.header["pid"] = static_cast<long>(getpid());
  send(hello, 0);
  Message reply = recv(0);
  if (reply.type == MsgType::kRefuse) {
    std::cerr << "mlfb-" << model.name << " worker (rank " << role.world_rank << ") refused by the hub: "
              << (reply.header.is_object() ? reply.header.value("reason", std::string("?"))
                                           : std::string("?"))
              << "\n";
    MPI_Finalize();
    return static_cast<int>(ExitCode::kInputError);
  }

  while (true) {
    MPI_Status st;
    wait_for_message(st);
    if (st.MPI_TAG == static_cast<int>(MsgType::kRawEcho)) {
      int count = 0;
      MPI_Get_count(&st, MPI_BYTE, &count);
      std::vector<std::uint8_t> raw(static_cast<std::size_t>(count));
      MPI_Recv(raw.data(), count, MPI_BYTE, 0, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      MPI_Send(raw.data(), count, MPI_BYTE, 0, st.MPI_TAG, MPI_COMM_WORLD);
      continue;
    }
    Message m = recv(0);
    if (m.type == MsgType::kStop) break;
    if (m.type == MsgType::kEcho) {
      send(m, 0);
      continue;
    }
    if (m.type != MsgType::kTask) continue;
    TaskSpec spec;
    spec.key = m.header.at("key").get<std::string>();
    spec.model = m.header.at("model").get<std::string>();
    spec.scene = m.header.at("scene");
    spec.seed = m.header.at("seed").get<std::uint64_t>();
    spec.time_limit_s = m.header.value("time_limit_s", 0.0);
    spec.attempt = m.header.value("attempt", 0);

    TaskContext ctx([&](double fraction) {
      Message p{MsgType::kProgress, Json::object(), {}};
      p.header["key"] = spec.key;
      p.header["fraction"] = fraction;
      send(p, 0);
    });
    Message res{MsgType::kResult, Json::object(), {}};
    res.header["key"] = spec.key;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      TaskOutput out = model.run(spec, ctx);
      res.header["ok"] = true;
      res.header["observables"] = std::move(out.observables);
      res.records = std::move(out.records);
    } catch (const std::exception& e) {
      res.header["ok"] = false;
      res.header["kind"] = error_kind(model, e);
      res.header["reason"] = e.what();
      res.records.clear();
    }
    res.header["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    send(res, 0);
  }
  MPI_Finalize();
  return 0;
}

}  // namespace mlfb::coupler

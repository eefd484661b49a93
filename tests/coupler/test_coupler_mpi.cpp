// Whole campaign jobs (mpirun, MPMD hub + mlfb-hcs workers): failure policies, kill -9 and resume,
// handshake refusal.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

#include "mlfb/coupler/journal.hpp"

namespace fs = std::filesystem;
using mlfb::coupler::Journal;
using mlfb::coupler::Json;

namespace {

const fs::path kBin = MLFB_TEST_BIN_DIR;
const fs::path kData = MLFB_TEST_DATA_DIR;

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("mlfb_coupler_mpi_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

/// Runs a shell command, returns (exit status, stdout+stderr).
std::pair<int, std::string> run(const std::string& cmd) {
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  std::string out;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  char buf[4096];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int st = p ? pclose(p) : -1;
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

std::string mlfb() {
  return (kBin / "mlfb").string();
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::vector<Json> events(const std::vector<Json>& j, const std::string& ev) {
  std::vector<Json> out;
  for (const auto& r : j)
    if (r.value("event", std::string()) == ev) out.push_back(r);
  return out;
}

TEST(CampaignMpi, FailingTasksAreRecordedAndFollowTheirPolicy) {
  const fs::path d = fresh_dir("failures");
  auto [rc, out] =
      run(mlfb() + " campaign run " + (kData / "failures.toml").string() + " --dir " + d.string());
  ASSERT_EQ(rc, 0) << out;
  const auto journal = Journal::read(d / "journal.jsonl");
  std::ifstream in(d / "results.json");
  const Json res = Json::parse(in);
  // The throwing task: skipped, with the model's reason.
  const Json& thr = res["stages"]["throws"];
  EXPECT_EQ(thr["n_ok"], 1);
  EXPECT_EQ(thr["points"][1]["failure"]["kind"], "input");
  const std::string reason = thr["points"][1]["failure"]["reason"].get<std::string>();
  EXPECT_NE(reason.find("1.5"), std::string::npos) << reason;  // the model's own words, naming the value
  EXPECT_NE(reason.find("out of range"), std::string::npos) << reason;
  // The slow task: two attempts (retry with a new seed), both journaled as time_limit.
  const Json& slow = res["stages"]["too_slow"];
  EXPECT_EQ(slow["points"][0]["ok"], true);
  EXPECT_EQ(slow["points"][1]["ok"], false);
  EXPECT_EQ(slow["points"][1]["attempts"], 2);
  EXPECT_EQ(slow["points"][1]["failure"]["kind"], "time_limit");
  int time_limit_failures = 0;
  for (const auto& r : events(journal, "result"))
    if (!r["ok"].get<bool>() && r["kind"] == "time_limit") ++time_limit_failures;
  EXPECT_EQ(time_limit_failures, 2);
  ASSERT_EQ(events(journal, "retry").size(), 1u);
  EXPECT_NE(events(journal, "retry")[0]["key"], events(journal, "retry")[0]["new_key"]);
  // Status reads the journal.
  auto [src, status] = run(mlfb() + " campaign status " + d.string());
  EXPECT_EQ(src, 0);
  EXPECT_NE(status.find("finished"), std::string::npos) << status;
  fs::remove_all(d);
}

TEST(CampaignMpi, StopPolicyStopsTheCampaignKeepingFinishedWork) {
  const fs::path d = fresh_dir("stop");
  auto [rc, out] = run(mlfb() + " campaign run " + (kData / "stop.toml").string() + " --dir " + d.string());
  EXPECT_EQ(rc, 1) << out;
  const auto journal = Journal::read(d / "journal.jsonl");
  EXPECT_EQ(events(journal, "stop").size(), 1u);
  std::set<std::string> done;
  for (const auto& r : events(journal, "stage_done")) done.insert(r["stage"]);
  EXPECT_TRUE(done.count("first"));
  EXPECT_FALSE(done.count("never"));
  EXPECT_TRUE(fs::exists(d / "results" / "first.json"));
  // A resume replays the journaled failure instead of running it again, and stops the same way.
  auto [rc2, out2] = run(mlfb() + " campaign resume " + d.string());
  EXPECT_EQ(rc2, 1) << out2;
  const auto j2 = Journal::read(d / "journal.jsonl");
  EXPECT_EQ(events(j2, "dispatch").size(), events(journal, "dispatch").size());
  EXPECT_EQ(events(j2, "replayed_failure").size(), 1u);
  fs::remove_all(d);
}

TEST(CampaignMpi, KillNineThenResumeRedoesNoFinishedTask) {
  const fs::path ref = fresh_dir("kill_ref");
  auto [rc0, out0] =
      run(mlfb() + " campaign run " + (kData / "kill.toml").string() + " --dir " + ref.string());
  ASSERT_EQ(rc0, 0) << out0;

  const fs::path d = fresh_dir("kill");
  setenv("OMPI_ALLOW_RUN_AS_ROOT", "1", 1);
  setenv("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1", 1);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    setpgid(0, 0);
    const std::string exe = mlfb(), file = (kData / "kill.toml").string(), dir = d.string();
    execl(exe.c_str(), exe.c_str(), "campaign", "run", file.c_str(), "--dir", dir.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  setpgid(pid, pid);
  // Wait until some tasks have finished, then kill the whole job (mlfb, mpirun, hub, workers).
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t finished = 0;
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120)) {
    finished = events(Journal::read(d / "journal.jsonl"), "result").size();
    if (finished >= 10) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GE(finished, 10u) << "the campaign did not get going";
  kill(-pid, SIGKILL);
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFSIGNALED(st));
  // Open MPI starts the hub and the workers in process groups of their own: they outlive the killed
  // mpirun until they notice it is gone, and the hub may append a few records meanwhile. Wait until
  // the journal has not changed for a second before taking it as the state at the kill.
  const std::size_t at_kill = Journal::read(d / "journal.jsonl").size();
  auto journal_size = [&] {
    return fs::exists(d / "journal.jsonl") ? fs::file_size(d / "journal.jsonl") : 0;
  };
  for (int stable = 0, i = 0; stable < 4 && i < 120; ++i) {
    const auto s0 = journal_size();
    std::this_thread::sleep_for(std::chrono::milliseconds(250));
    stable = journal_size() == s0 ? stable + 1 : 0;
  }
  const auto before = Journal::read(d / "journal.jsonl");
  std::cout << "[ kill -9 ] journal records written after mpirun was killed: " << before.size() - at_kill
            << "\n";
  std::set<std::string> done_before;
  for (const auto& r : events(before, "result"))
    if (r["ok"].get<bool>()) done_before.insert(r["key"]);
  ASSERT_LT(done_before.size(), 48u) << "killed too late to test anything";
  ASSERT_FALSE(fs::exists(d / "results.json"));

  auto [rc, out] = run(mlfb() + " campaign resume " + d.string());
  ASSERT_EQ(rc, 0) << out;
  const auto after = Journal::read(d / "journal.jsonl");
  ASSERT_GT(after.size(), before.size());
  int reruns = 0, dispatched_after = 0;
  for (std::size_t i = before.size(); i < after.size(); ++i) {
    if (after[i].value("event", std::string()) != "dispatch") continue;
    ++dispatched_after;
    if (done_before.count(after[i]["key"])) ++reruns;
  }
  EXPECT_EQ(reruns, 0);
  EXPECT_LE(static_cast<std::size_t>(dispatched_after) + done_before.size(),
            48u + 2u);  // + those killed mid-run
  std::cout << "[ kill -9 ] finished before kill: " << done_before.size()
            << ", dispatched after resume: " << dispatched_after << ", finished tasks run again: " << reruns
            << "\n";
  // The resumed campaign's results and closure collection are byte-identical to an uninterrupted run.
  EXPECT_EQ(slurp(d / "results.json"), slurp(ref / "results.json"));
  EXPECT_EQ(slurp(d / "closures.h5"), slurp(ref / "closures.h5"));
  EXPECT_FALSE(slurp(ref / "closures.h5").empty());
  // Running it again in a third directory is served from nothing but yields the same bytes; resuming
  // the finished campaign dispatches nothing.
  auto [rc2, out2] = run(mlfb() + " campaign resume " + d.string());
  ASSERT_EQ(rc2, 0) << out2;
  const auto again = Journal::read(d / "journal.jsonl");
  EXPECT_EQ(events(again, "dispatch").size(), events(after, "dispatch").size());
  EXPECT_EQ(slurp(d / "results.json"), slurp(ref / "results.json"));
  fs::remove_all(d);
  fs::remove_all(ref);
}

TEST(CampaignMpi, CalibrationAgainstAnotherStageRecoversItsParameter) {
  const fs::path d = fresh_dir("calstage");
  auto [rc, out] =
      run(mlfb() + " campaign run " + (kData / "calibrate_stage.toml").string() + " --dir " + d.string());
  ASSERT_EQ(rc, 0) << out;
  std::ifstream in(d / "results.json");
  const Json res = Json::parse(in);
  // The deterministic cooling model run by the target stage with e = 0.83 (curve) and e = 0.77
  // (observable over four points): the calibration finds the e it ran with. The residual difference
  // comes from CVODE output at other times only (rtol 1e-10), far below the 1e-3 asked for.
  const Json& curve = res["stages"]["cal_curve"];
  EXPECT_EQ(curve["target"]["stage"], "truth");
  EXPECT_EQ(curve["target"]["mode"], "curve");
  EXPECT_EQ(curve["target"]["points"], 20);
  EXPECT_NEAR(curve["optimum"]["e"].get<double>(), 0.83, 1e-3) << curve.dump(2);
  EXPECT_LT(curve["misfit"].get<double>(), 1e-10);
  const Json& pts = res["stages"]["cal_points"];
  EXPECT_EQ(pts["target"]["mode"], "points");
  EXPECT_EQ(pts["target"]["points"], 4);
  EXPECT_NEAR(pts["optimum"]["e"].get<double>(), 0.77, 1e-3) << pts.dump(2);
  // The target stage is an input: the calibration started after it was done.
  const auto journal = Journal::read(d / "journal.jsonl");
  long truth_done = -1, cal_start = -1;
  for (const auto& r : journal) {
    if (r.value("event", std::string()) == "stage_done" && r["stage"] == "truth") truth_done = r["seq"];
    if (r.value("event", std::string()) == "stage_start" && r["stage"] == "cal_curve") cal_start = r["seq"];
  }
  ASSERT_GT(truth_done, 0);
  EXPECT_GT(cal_start, truth_done);
  fs::remove_all(d);
}

TEST(CampaignMpi, HandshakeRefusesWorkerOfAnotherCodeVersion) {
  const fs::path d = fresh_dir("handshake");
  const std::string cmd = "mpirun --oversubscribe --bind-to none -n 1 " + (kBin / "mlfb-hub").string() +
                          " --dir " + d.string() + " --campaign " + (kData / "stop.toml").string() +
                          " : -n 1 " + (kBin / "mlfb-hcs").string() +
                          " --worker --announce-version bogus-1.0";
  auto [rc, out] = run(cmd);
  EXPECT_NE(rc, 0) << out;
  EXPECT_NE(out.find("code version 'bogus-1.0'"), std::string::npos) << out;
  EXPECT_NE(out.find("no worker runs model 'hcs'"), std::string::npos) << out;
  fs::remove_all(d);
}

}  // namespace

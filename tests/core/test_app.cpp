// The model-program front end: exit codes, nothing created for bad input, the run directory files and
// their hashes, NumericalError handling, stop on SIGTERM with a checkpoint, schema output.
#include <csignal>

#include <gtest/gtest.h>

#include "mlfb/core/app.hpp"
#include "mlfb/core/hash.hpp"
#include "mlfb/version.hpp"
#include "tmpdir.hpp"
#include "walk_model.hpp"

namespace fs = std::filesystem;

namespace mlfb {
namespace {

using test::read_file;
using test::TempDir;
using test::write_file;

int run_cli(const std::vector<std::string>& args) {
  std::vector<std::string> words{"mlfb-walk"};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  argv.reserve(words.size());
  for (std::string& w : words) argv.push_back(&w[0]);
  return run_model_program(static_cast<int>(argv.size()), argv.data(), test::walk_program());
}

/// `run SCENE --out OUT [extra ...]` with stderr captured: the exit status and what was printed.
struct Captured {
  int rc;
  std::string err;
};
Captured run_scene(const fs::path& scene, const fs::path& out, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"run", scene.string(), "--out", out.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  testing::internal::CaptureStderr();
  const int rc = run_cli(args);
  return {rc, testing::internal::GetCapturedStderr()};
}

TEST(App, BadSceneExitsTwoAndCreatesNothing) {
  TempDir tmp;
  write_file(tmp / "bad.toml", "[walk]\nparticles = 16\nstepz = 10\n");
  auto [rc, err] = run_scene(tmp / "bad.toml", tmp / "run");
  EXPECT_EQ(rc, 2);
  EXPECT_FALSE(fs::exists(tmp / "run"));
  EXPECT_EQ(err,
            "mlfb-walk: error: " + (tmp / "bad.toml").string() +
                ":3:1: key 'walk.stepz': unknown key (did you mean 'walk.steps'?); allowed keys in 'walk': "
                "walk.particles, walk.steps, walk.dt, walk.gamma, walk.diffusivity\n");
  // A bad --set, a missing scene and a bad --log-level are input errors too, and create nothing.
  write_file(tmp / "ok.toml", "[walk]\nsteps = 3\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(
      run_cli({"run", (tmp / "ok.toml").string(), "--out", (tmp / "run").string(), "--set", "walk.dt=-1"}),
      2);
  EXPECT_EQ(run_cli({"run", (tmp / "none.toml").string(), "--out", (tmp / "run").string()}), 2);
  EXPECT_EQ(run_cli({"run", (tmp / "ok.toml").string(), "--out", (tmp / "run").string(), "--log-level", "x"}),
            2);
  EXPECT_EQ(run_cli({"run", (tmp / "ok.toml").string(), "--out", (tmp / "run").string(), "--restart",
                     (tmp / "none.h5").string()}),
            2);
  EXPECT_EQ(run_cli({"run", (tmp / "ok.toml").string()}), 2);  // --out missing
  err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("--set 'walk.dt=-1': key 'walk.dt': -1 is out of range; allowed float in [1e-09, 1] s"),
            std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(tmp / "run"));
}

TEST(App, RefusedRunDirectoryIsLeftAlone) {
  TempDir tmp;
  write_file(tmp / "ok.toml", "[walk]\nsteps = 3\n");
  fs::create_directory(tmp / "run");
  write_file(tmp / "run/summary.json", "old");
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_cli({"run", (tmp / "ok.toml").string(), "--out", (tmp / "run").string()}), 2);
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("--force"), std::string::npos);
  EXPECT_EQ(read_file(tmp / "run/summary.json"), "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(tmp / "run"), fs::directory_iterator()), 1);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_cli({"run", (tmp / "ok.toml").string(), "--out", (tmp / "run").string(), "--force"}), 0);
  testing::internal::GetCapturedStderr();
  EXPECT_NE(read_file(tmp / "run/summary.json"), "old");
}

TEST(App, RunWritesSceneLogSummaryWithHashes) {
  TempDir tmp;
  write_file(tmp / "walk.toml", "seed = 5\n[walk]\nsteps = 20\n");
  const auto [rc, err] =
      run_scene(tmp / "walk.toml", tmp / "run",
                {"--set", "walk.particles=8", "--log-level", "debug", "--progress-interval", "100"});
  ASSERT_EQ(rc, 0) << err;
  for (const char* f : {"scene.toml", "log.txt", "summary.json", "series.csv", "series.h5", "checkpoint.h5"})
    EXPECT_TRUE(fs::exists(tmp / "run" / f)) << f;
  // The resolved scene has the override and the defaults, and the seed.
  std::string resolved = read_file(tmp / "run/scene.toml");
  EXPECT_NE(resolved.find("particles = 8"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("gamma = 2.0"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("seed = 5"), std::string::npos) << resolved;
  Json j = Json::parse(read_file(tmp / "run/summary.json"));
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["exit_code"], 0);
  EXPECT_EQ(j["code_version"], kCodeVersion);
  EXPECT_EQ(j["input_hashes"]["scene_file"], sha256_file(tmp / "walk.toml"));
  EXPECT_EQ(j["input_hashes"]["resolved_scene"], sha256_file(tmp / "run/scene.toml"));
  EXPECT_EQ(j["observables"]["steps"], 20);
  EXPECT_NE(j["command_line"].get<std::string>().find("--set walk.particles=8"), std::string::npos);
  EXPECT_GE(j["wall_time_s"].get<double>(), 0.0);
  std::string log = read_file(tmp / "run/log.txt");
  EXPECT_NE(log.find("finished: ok"), std::string::npos) << log;
  EXPECT_NE(log.find("debug: checkpoint written"), std::string::npos) << log;
  // The series has one row per step; t of the last row is steps * dt.
  Json obs = j["observables"];
  std::string csv = read_file(tmp / "run/series.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 21);
  EXPECT_NE(csv.find("\n0.2,"), std::string::npos) << csv;
}

TEST(App, SceneTextInsteadOfFile) {
  TempDir tmp;
  RunOptions o;
  o.scene_file = "task-17.toml";  // only a name for messages; not read
  o.scene_text = "[walk]\nsteps = 4\nparticles = 2\n";
  o.out = tmp / "run";
  o.log_level = LogLevel::kError;
  o.progress.tty = 0;
  EXPECT_EQ(run_model(test::walk_program(), o), 0);
  Json j = Json::parse(read_file(tmp / "run/summary.json"));
  EXPECT_EQ(j["observables"]["steps"], 4);
  EXPECT_EQ(j["input_hashes"]["scene_file"], sha256_hex(*o.scene_text));
  o.scene_text = "[walk]\nsteps = -4\n";
  o.out = tmp / "run2";
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_model(test::walk_program(), o), 2);
  std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("task-17.toml:2:9: key 'walk.steps': -4 is out of range"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(tmp / "run2"));
}

TEST(App, NumericalErrorExitsThreeAfterSaving) {
  TempDir tmp;
  write_file(tmp / "walk.toml", "[walk]\nsteps = 50\n[control]\nfail_at = 10\n");
  const auto [rc, err] = run_scene(tmp / "walk.toml", tmp / "run");
  EXPECT_EQ(rc, 3);
  EXPECT_NE(err.find("error: walk: blow-up at step 10"), std::string::npos) << err;
  Json j = Json::parse(read_file(tmp / "run/summary.json"));
  EXPECT_EQ(j["status"], "numerical_error");
  EXPECT_EQ(j["exit_code"], 3);
  EXPECT_EQ(j["error"], "walk: blow-up at step 10");
  // The series writer was closed while unwinding: the 10 completed steps are on disk.
  std::string csv = read_file(tmp / "run/series.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 11);
}

TEST(App, SignalStopsTheRunWithACheckpointAndExits128PlusSignal) {
  TempDir tmp;
  write_file(tmp / "walk.toml", "[walk]\nsteps = 50\n[control]\nsignal_at = 10\n");
  const auto [rc, err] = run_scene(tmp / "walk.toml", tmp / "run");
  EXPECT_EQ(rc, 128 + SIGTERM);
  EXPECT_NE(err.find("stopped by signal 15 (SIGTERM); continue with --restart"), std::string::npos) << err;
  Json j = Json::parse(read_file(tmp / "run/summary.json"));
  EXPECT_EQ(j["status"], "interrupted");
  EXPECT_EQ(j["exit_code"], 128 + SIGTERM);
  // The step that raised the signal completed (11 rows), the next one saw the flag and saved.
  EXPECT_EQ(j["observables"]["interrupted_at"], 11);
  ASSERT_TRUE(fs::exists(tmp / "run/checkpoint.h5"));
  EXPECT_EQ(Checkpoint::load(tmp / "run/checkpoint.h5").integer("walk.step"), 11);
  // The handlers are restored after the run: SIGTERM has its default action again.
  struct sigaction now = {};
  sigaction(SIGTERM, nullptr, &now);
  EXPECT_EQ(now.sa_handler, SIG_DFL);
  // The restart runs to the end.
  write_file(tmp / "walk2.toml", "[walk]\nsteps = 50\n");
  EXPECT_EQ(run_cli({"run", (tmp / "walk2.toml").string(), "--out", (tmp / "rest").string(), "--restart",
                     (tmp / "run/checkpoint.h5").string()}),
            0);
  EXPECT_EQ(Json::parse(read_file(tmp / "rest/summary.json"))["observables"]["steps"], 50);
}

TEST(App, SecondSignalTerminatesAsUsual) {
  // The handler is one-shot: a run that does not poll can still be stopped with a second signal.
  EXPECT_EXIT(
      {
        InterruptGuard guard;
        std::raise(SIGTERM);
        if (interrupt_signal() != SIGTERM) std::exit(1);
        std::raise(SIGTERM);
        std::exit(0);
      },
      testing::KilledBySignal(SIGTERM), "");
}

TEST(App, SchemaVersionAndHelp) {
  TempDir tmp;
  EXPECT_EQ(run_cli({"schema", "--markdown", "--output", (tmp / "keys.md").string()}), 0);
  std::string md = read_file(tmp / "keys.md");
  EXPECT_EQ(md.rfind("# mlfb-walk scene keys\n", 0), 0u);
  EXPECT_NE(md.find("| `walk.dt` | float | s | `0.01` | [1e-09, 1] | time step |"), std::string::npos) << md;
  EXPECT_NE(md.find("| `seed` | int |"), std::string::npos) << md;  // added by the front end
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_cli({"schema"}), 0);
  std::string tpl = testing::internal::GetCapturedStdout();
  EXPECT_NE(tpl.find("walk.dt = 0.01"), std::string::npos) << tpl;
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_cli({"--version"}), 0);
  EXPECT_NE(testing::internal::GetCapturedStdout().find(kCodeVersion), std::string::npos);
  testing::internal::CaptureStdout();
  EXPECT_EQ(run_cli({"--help"}), 0);
  std::string help = testing::internal::GetCapturedStdout();
  EXPECT_NE(help.find("run"), std::string::npos);
  EXPECT_NE(help.find("schema"), std::string::npos);
  testing::internal::CaptureStderr();
  EXPECT_EQ(run_cli({"frobnicate"}), 2);
  testing::internal::GetCapturedStderr();
}

}  // namespace
}  // namespace mlfb

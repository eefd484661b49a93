// mlfb-flow as a user runs it: bad scenes, refused run directories, restart, the cavity pipeline.
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../core/tmpdir.hpp"
#include "mlfb/core/checkpoint.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int status;
  std::string output;  // stdout and stderr
};

Result run(const std::string& args) {
  std::string cmd = std::string(MLFB_FLOW_EXE) + " " + args + " 2>&1";
  Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), p) != nullptr) r.output += buf.data();
  int st = pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string read(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

class FlowProgram : public ::testing::Test {
 protected:
  fs::path scene(const std::string& text) {
    const fs::path f = dir_ / "scene.toml";
    mlfb::test::write_file(f, text);
    return f;
  }
  mlfb::test::TempDir tmp_;
  const fs::path dir_ = tmp_.path();
};

const char* kSmallCavity = R"(
[grid]
cells = [8, 8, 1]
[fluid]
mu = 0.01
[boundary.y_high]
velocity = [1.0, 0.0, 0.0]
)";

TEST_F(FlowProgram, UnknownKeyIsOneLineErrorWithPosition) {
  fs::path f = scene("[fluid]\nviscosity = 1.0\n");
  Result r = run("run " + f.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(f.string() + ":2:1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("fluid.viscosity"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(FlowProgram, NegativeViscosityNamesKeyAndRange) {
  fs::path f = scene("[fluid]\nmu = -1.0\n");
  Result r = run("run " + f.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("fluid.mu"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("allowed"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(FlowProgram, WrongTypeIsAnError) {
  fs::path f = scene("[grid]\ncells = \"many\"\n");
  Result r = run("run " + f.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("grid.cells"), std::string::npos) << r.output;
}

TEST_F(FlowProgram, BadOverrideIsAnError) {
  fs::path f = scene(kSmallCavity);
  Result r = run("run " + f.string() + " --out " + (dir_ / "out").string() + " --set solver.scheme=central");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("solver.scheme"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("barton"), std::string::npos) << r.output;
}

TEST_F(FlowProgram, ExistingRunDirectoryIsLeftUntouched) {
  fs::path f = scene(kSmallCavity);
  fs::path out = dir_ / "out";
  fs::create_directories(out);
  std::ofstream(out / "summary.json") << "{\"earlier\": true}";
  Result r = run("run " + f.string() + " --out " + out.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--force"), std::string::npos) << r.output;
  EXPECT_EQ(read(out / "summary.json"), "{\"earlier\": true}");
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator{}), 1);
}

// A transient run stopped half-way and restarted from its checkpoint ends bitwise where the
// uninterrupted run ends (reference: the uninterrupted run itself; tolerance: zero).
TEST_F(FlowProgram, RestartIsBitwiseIdentical) {
  fs::path f = scene(std::string(kSmallCavity) + "[run]\nmode = \"transient\"\ndt = 0.01\n");
  ASSERT_EQ(run("run " + f.string() + " --out " + (dir_ / "full").string() + " --set run.t_end=0.2").status,
            0);
  ASSERT_EQ(run("run " + f.string() + " --out " + (dir_ / "half").string() + " --set run.t_end=0.1").status,
            0);
  Result r = run("run " + f.string() + " --out " + (dir_ / "rest").string() +
                 " --set run.t_end=0.2 --restart " + (dir_ / "half" / "checkpoint.h5").string());
  ASSERT_EQ(r.status, 0) << r.output;
  mlfb::Checkpoint full = mlfb::Checkpoint::load(dir_ / "full" / "checkpoint.h5");
  mlfb::Checkpoint rest = mlfb::Checkpoint::load(dir_ / "rest" / "checkpoint.h5");
  EXPECT_EQ(full.integer("flow.step"), 20);
  EXPECT_EQ(rest.integer("flow.step"), 20);
  for (const char* name : {"flow.u", "flow.v", "flow.p"}) {
    const auto& a = full.reals(name);
    const auto& b = rest.reals(name);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), a.size() * sizeof(double))) << name;
  }
  // The run moved: the lid has set the fluid in motion.
  double umax = 0.0;
  for (double u : full.reals("flow.u")) umax = std::max(umax, std::abs(u));
  EXPECT_GT(umax, 0.1);
}

// The shipped cavity scene through the program: run directory contents and the Ghia comparison.
TEST_F(FlowProgram, CavitySceneWritesResultsAndComparison) {
  fs::path out = dir_ / "cavity";
  Result r = run("run " + std::string(MLFB_SOURCE_DIR) + "/experiments/lid_driven_cavity/scene.toml --out " +
                 out.string() + " --set 'grid.cells=[33,33,1]'");
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* file : {"scene.toml", "summary.json", "log.txt", "fields.h5", "fields.xdmf",
                           "checkpoint.h5", "centreline.csv"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
  auto summary = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  EXPECT_TRUE(summary["observables"]["diagnostics"]["converged"].get<bool>());
  // At 33 cells Barton's measured max error is 0.0068 and upwind's 0.022 (docs/flow.md): 0.01 passes
  // the second-order scheme with margin and fails the first-order one.
  EXPECT_LT(summary["observables"]["ghia"]["u_max_error"].get<double>(), MLFB_CAVITY_SCENE_TOL);
  EXPECT_LT(summary["observables"]["ghia"]["v_max_error"].get<double>(), MLFB_CAVITY_SCENE_TOL);
}

}  // namespace

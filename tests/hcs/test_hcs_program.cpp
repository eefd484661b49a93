// mlfb-hcs as a user and a campaign run it: scene errors, run directories against the closed-form
// cooling curves, --set, the synthetic targets of experiments/hcs_synthetic, the worker's scene path.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "../core/tmpdir.hpp"
#include "mlfb/core/error.hpp"
#include "mlfb/core/h5.hpp"
#include "mlfb/hcs/program.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int status;
  std::string output;  // stdout and stderr
};

/// Runs the program in this process with the command line "mlfb-hcs ARGS" (words split at spaces).
Result run(const std::string& args) {
  std::vector<std::string> words{"mlfb-hcs"};
  std::istringstream in(args);
  for (std::string w; in >> w;) words.push_back(w);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const int status = mlfb::hcs::hcs_main(static_cast<int>(argv.size()), argv.data());
  std::string out = testing::internal::GetCapturedStdout();
  return {status, out + testing::internal::GetCapturedStderr()};
}

std::string read(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Rows of a CSV file without comment lines and header: columns as numbers.
std::vector<std::vector<double>> csv_rows(const fs::path& f) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(read(f));
  bool header = true;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    std::vector<double> row;
    std::istringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) row.push_back(std::stod(c));
    rows.push_back(row);
  }
  return rows;
}

/// Lines of a file that are not comments (header and data).
std::string data_lines(const fs::path& f) {
  std::string out;
  std::istringstream in(read(f));
  for (std::string line; std::getline(in, line);)
    if (!line.empty() && line[0] != '#') out += line + "\n";
  return out;
}

/// Carnahan & Starling (1969): g0 = (1 - phi/2) / (1 - phi)^3.
double g0_cs(double phi) {
  return (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);
}

/// A of dtheta/dt = -A theta^3/2 for the Jenkins-Savage dissipation: 8 (1 - e^2) phi g0 / (d sqrt(pi)).
double coeff_a(double e, double phi, double d) {
  return 8.0 * (1.0 - e * e) * phi * g0_cs(phi) / (d * std::sqrt(std::numbers::pi));
}

class HcsProgram : public ::testing::Test {
 protected:
  fs::path scene(const std::string& text) {
    const fs::path f = dir_ / "scene.toml";
    mlfb::test::write_file(f, text);
    return f;
  }
  mlfb::test::TempDir tmp_;
  const fs::path dir_ = tmp_.path();
};

TEST_F(HcsProgram, UnknownKeyIsOneLineErrorWithPosition) {
  const fs::path f = scene("[hcs]\ne = 0.9\nrestitution = 0.9\n");
  const Result r = run("run " + f.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(f.string() + ":3:1"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("hcs.restitution"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(HcsProgram, OutOfRangeValueNamesKeyAndRange) {
  const fs::path f = scene("[hcs]\neps_s = 0.7\n");
  const Result r = run("run " + f.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find(f.string() + ":2:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("key 'hcs.eps_s': 0.7 is out of range; allowed float in [1e-06, 0.6]"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
  // A missing closure database is bad input too (exit 2), reported in summary.json.
  const fs::path c = scene("[hcs]\ndissipation = 'closure'\nclosure_file = 'nowhere.h5'\n");
  const Result rc = run("run " + c.string() + " --out " + (dir_ / "closure").string());
  EXPECT_EQ(rc.status, 2) << rc.output;
  const auto summary = nlohmann::json::parse(read(dir_ / "closure" / "summary.json"));
  EXPECT_EQ(summary["status"], "input_error");
  EXPECT_NE(summary["error"].get<std::string>().find("nowhere.h5"), std::string::npos) << summary.dump();
}

TEST_F(HcsProgram, RunDirectoryHoldsHaffsLaw) {
  // Dry: theta/theta0 = (1 + t/tau)^-2 with t/tau = A sqrt(theta0) t / 2 (Haff 1983).
  const double e = 0.8, phi = 0.0101, d = 1e-3, theta0 = 1e-2;
  const fs::path f = scene("[hcs]\ne = 0.8\neps_s = 0.0101\nt_out_star = [1.0, 10.0, 100.0, 1000.0]\n");
  const fs::path out = dir_ / "out";
  const Result r = run("run " + f.string() + " --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto rows = csv_rows(out / "series.csv");
  ASSERT_EQ(rows.size(), 4u);
  const double a = coeff_a(e, phi, d), t_unit = d / std::sqrt(theta0);
  for (const auto& row : rows) {
    const double t = row[0] * t_unit;
    const double ref = 1.0 / std::pow(1.0 + 0.5 * a * std::sqrt(theta0) * t, 2);
    EXPECT_NEAR(row[1], ref, 1e-8 * ref) << "t* = " << row[0];
    EXPECT_DOUBLE_EQ(row[2], t);                // t [s]
    EXPECT_DOUBLE_EQ(row[3], row[1] * theta0);  // theta [m2/s2]
  }
  EXPECT_EQ(read(out / "series.csv").substr(0, 47), "t_star [1],theta_ratio [1],t [s],theta [m2/s2]\n");
  // series.h5 holds the same columns.
  const auto h5 = mlfb::h5::File::open(out / "series.h5");
  const auto theta_ratio = h5.read<double>("/theta_ratio");
  ASSERT_EQ(theta_ratio.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) EXPECT_EQ(theta_ratio[k], rows[k][1]);
  // summary.json: Haff's tau = 2 / (A sqrt(theta0)); the CVODE root at theta0/4 is the same time.
  const auto summary = nlohmann::json::parse(read(out / "summary.json"));
  EXPECT_EQ(summary["status"], "ok");
  const double tau = 2.0 / (a * std::sqrt(theta0));
  EXPECT_NEAR(summary["observables"]["tau_haff_s"].get<double>(), tau, 1e-12 * tau);
  EXPECT_NEAR(summary["observables"]["tau_quarter_s"].get<double>(), tau, 1e-6 * tau);
  // The resolved scene runs again to the same curve.
  const Result again = run("run " + (out / "scene.toml").string() + " --out " + (dir_ / "again").string());
  ASSERT_EQ(again.status, 0) << again.output;
  EXPECT_EQ(read(dir_ / "again" / "series.csv"), read(out / "series.csv"));
  EXPECT_EQ(read(dir_ / "again" / "scene.toml"), read(out / "scene.toml"));
  // A non-empty run directory is refused without --force.
  EXPECT_EQ(run("run " + f.string() + " --out " + out.string()).status, 2);
}

TEST_F(HcsProgram, SetOverridesGiveTheDampedClosedForm) {
  // Stokes damping B = 36 mu_g / (rho_s d^2): theta^-1/2 = (theta0^-1/2 + A/B) exp(B t/2) - A/B.
  const double e = 0.8, phi = 0.0101, d = 1e-4, theta0 = 1e-2, mu = 1.8e-5, rho = 2500.0;
  const fs::path f = scene("[hcs]\nt_out_star = [1.0, 30.0, 300.0]\n");
  const Result r = run("run " + f.string() + " --out " + (dir_ / "out").string() +
                       " --set hcs.mu_g=1.8e-5 --set hcs.d_p=1e-4");
  ASSERT_EQ(r.status, 0) << r.output;
  const double a = coeff_a(e, phi, d), b = 36.0 * mu / (rho * d * d), t_unit = d / std::sqrt(theta0);
  const auto rows = csv_rows(dir_ / "out" / "series.csv");
  ASSERT_EQ(rows.size(), 3u);
  for (const auto& row : rows) {
    const double t = row[0] * t_unit;
    const double u = (1.0 / std::sqrt(theta0) + a / b) * std::exp(0.5 * b * t) - a / b;
    const double ref = 1.0 / (u * u * theta0);
    EXPECT_NEAR(row[1], ref, 1e-7 * ref) << "t* = " << row[0];
  }
  EXPECT_NE(read(dir_ / "out" / "scene.toml").find("mu_g = 1.8e-05"), std::string::npos);
  // A bad override is a one-line error naming it.
  const Result bad = run("run " + f.string() + " --out " + (dir_ / "bad").string() + " --set hcs.e=2");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--set 'hcs.e=2': key 'hcs.e'"), std::string::npos) << bad.output;
}

TEST_F(HcsProgram, SyntheticTargetsAreWhatTheirReadmeCommandsWrite) {
  const fs::path src = fs::path(MLFB_SOURCE_DIR) / "experiments" / "hcs_synthetic";
  const fs::path clean = dir_ / "clean.csv", noisy = dir_ / "noisy.csv";
  ASSERT_EQ(run("synth " + (src / "scene.toml").string() + " --out " + clean.string()).status, 0);
  ASSERT_EQ(run("synth " + (src / "scene.toml").string() + " --noise 0.02 --seed 11 --out " + noisy.string())
                .status,
            0);
  EXPECT_EQ(data_lines(clean), data_lines(src / "cooling_e0.85_eps0.1.csv"));
  EXPECT_EQ(data_lines(noisy), data_lines(src / "cooling_e0.85_eps0.1_noisy.csv"));
  // The noise-free target is Haff's law for e = 0.85, eps_s = 0.1 (scene.toml).
  const double a = coeff_a(0.85, 0.1, 1e-3), theta0 = 1e-2, t_unit = 1e-3 / std::sqrt(theta0);
  const auto rows = csv_rows(clean);
  ASSERT_EQ(rows.size(), 15u);
  for (const auto& row : rows) {
    const double ref = 1.0 / std::pow(1.0 + 0.5 * a * std::sqrt(theta0) * row[0] * t_unit, 2);
    EXPECT_NEAR(row[1], ref, 1e-8 * ref) << "t* = " << row[0];
  }
  // An existing target is not overwritten without --force.
  EXPECT_EQ(run("synth " + (src / "scene.toml").string() + " --out " + clean.string()).status, 2);
}

TEST_F(HcsProgram, SchemaReferenceInDocsIsCurrent) {
  const Result r = run("schema --markdown --output " + (dir_ / "keys.md").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(read(dir_ / "keys.md"), read(fs::path(MLFB_SOURCE_DIR) / "docs" / "scene-hcs.md"))
      << "regenerate with: cmake --build BUILD --target docs-mlfb-hcs";
}

TEST(HcsTaskScene, WorkerSceneValidatesLikeTheSceneFile) {
  // The hub's flat scene and the [hcs] table of a scene file give the same parameters.
  const mlfb::hcs::Json flat{{"e", 0.85}, {"eps_s", 0.1}, {"n_out", 5}, {"t_out_star", {1.0, 2.5}}};
  const auto from_task = mlfb::hcs::params_from_scene(mlfb::hcs::task_scene(flat, "task 0123"));
  const auto from_file = mlfb::hcs::params_from_scene(
      mlfb::Scene::parse(mlfb::program_schema(mlfb::hcs::hcs_program()),
                         "[hcs]\ne = 0.85\neps_s = 0.1\nn_out = 5\nt_out_star = [1.0, 2.5]\n", "scene.toml"));
  EXPECT_EQ(from_task.e, from_file.e);
  EXPECT_EQ(from_task.eps_s, from_file.eps_s);
  EXPECT_EQ(from_task.n_out, from_file.n_out);
  EXPECT_EQ(from_task.t_out_star, from_file.t_out_star);
  EXPECT_EQ(from_task.rtol, from_file.rtol);
  // Values pass through the TOML text unchanged (shortest round-trip form): calibration points are exact.
  const double x = 0.1 + 0.2;
  EXPECT_EQ(mlfb::hcs::params_from_scene(mlfb::hcs::task_scene({{"e", x}}, "t")).e, x);
  // The same errors as a scene file, naming the task.
  try {
    mlfb::hcs::task_scene({{"e", 1.5}}, "task 0123");
    FAIL();
  } catch (const mlfb::InputError& err) {
    const std::string m = err.what();
    EXPECT_EQ(m.rfind("task 0123:", 0), 0u) << m;
    EXPECT_NE(m.find("key 'hcs.e': 1.5 is out of range; allowed float in [0, 1]"), std::string::npos) << m;
  }
  EXPECT_THROW(mlfb::hcs::task_scene({{"restitution", 0.9}}, "t"), mlfb::InputError);
  EXPECT_THROW(mlfb::hcs::task_scene({{"n_out", 2.5}}, "t"), mlfb::InputError);
  EXPECT_THROW(mlfb::hcs::task_scene(mlfb::hcs::Json::array(), "t"), mlfb::InputError);
}

}  // namespace

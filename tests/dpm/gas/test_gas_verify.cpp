// Verification cases of the DPM gas coupling through the registry (same code as `mlfb verify`).
// Tolerances are the (terminal velocity 1%, Ergun 3%); the measured errors are in
// docs/validation.md.
#include <gtest/gtest.h>

#include <iostream>
#include <map>
#include <string>

#include "mlfb/core/verify.hpp"

namespace {

mlfb::Json run(const std::string& name, const std::map<std::string, std::string>& args) {
  const mlfb::Json r = mlfb::run_verify_case(name, args);
  std::cout << r.dump() << "\n";
  return r;
}

TEST(DpmGasVerify, TerminalVelocityWenYu) {
  const auto r = run("dpm_terminal_velocity", {});
  EXPECT_TRUE(r["passed"].get<bool>());
  EXPECT_LT(r["metrics"]["v_terminal_rel_error"].get<double>(), 0.01);
}

TEST(DpmGasVerify, TerminalVelocityVanDerHoefLighterSphere) {
  const auto r = run("dpm_terminal_velocity", {{"drag", "van_der_hoef"}, {"density", "1000"}});
  EXPECT_TRUE(r["passed"].get<bool>());
}

TEST(DpmGasVerify, TerminalVelocityFailsWhenStoppedEarly) {
  // after one relaxation time the sphere is still far from terminal: the case must fail
  const auto r = run("dpm_terminal_velocity", {{"t_end", "0.02"}});
  EXPECT_FALSE(r["passed"].get<bool>());
}

TEST(DpmGasVerify, ErgunBedSphereMapping) {
  for (const char* u : {"0.2", "1.0"}) {
    const auto r = run("dpm_ergun_bed", {{"u", u}});
    EXPECT_TRUE(r["passed"].get<bool>()) << "u = " << u;
  }
}

TEST(DpmGasVerify, ErgunBedCubeMappingLooseLattice) {
  const auto r = run("dpm_ergun_bed", {{"mapping", "cube"}, {"spacing", "1.1"}});
  EXPECT_TRUE(r["passed"].get<bool>());
}

}  // namespace

#pragma once
// A small deterministic model for the front-end and restart tests: N particles doing a damped random
// walk (Euler-Maruyama for the Ornstein-Uhlenbeck velocity dv = -gamma v dt + sqrt(2 D) dW, with
// Box-Muller normals built from raw 64-bit draws so that no distribution object holds hidden state).
// It can stop early with a checkpoint (stop_at), fail with a NumericalError (fail_at) and send itself
// SIGTERM (signal_at; it stops at the next step with a checkpoint when interrupt_signal() is set).
#include <cmath>
#include <csignal>
#include <numbers>

#include "mlfb/core/app.hpp"
#include "mlfb/core/error.hpp"
#include "mlfb/core/interrupt.hpp"
#include "mlfb/core/series.hpp"

namespace mlfb::test {

inline double unit_open(std::mt19937_64& g) {
  // (0, 1): 53 random bits, offset by half an ulp so that log() never sees 0.
  return (static_cast<double>(g() >> 11) + 0.5) * 0x1.0p-53;
}

inline double normal(std::mt19937_64& g) {
  double r = std::sqrt(-2.0 * std::log(unit_open(g)));
  return r * std::cos(2.0 * std::numbers::pi * unit_open(g));
}

inline ModelProgram walk_program() {
  ModelProgram p;
  p.name = "mlfb-walk";
  p.description = "Damped random walk (test model)";
  p.schema.integer("walk.particles", 16, 1, 100000, "number of walkers")
      .integer("walk.steps", 100, 0, 10000000, "time steps")
      .real("walk.dt", "s", 1e-2, 1e-9, 1.0, "time step")
      .real("walk.gamma", "1/s", 2.0, 0.0, 1e6, "velocity damping rate")
      .real("walk.diffusivity", "m2/s3", 0.5, 0.0, 1e6, "velocity diffusivity")
      .integer("control.stop_at", -1, -1, 10000000, "stop with a checkpoint before this step (-1: never)")
      .integer("control.fail_at", -1, -1, 10000000, "throw a NumericalError at this step (-1: never)")
      .integer("control.signal_at", -1, -1, 10000000, "raise SIGTERM at this step (-1: never)");
  p.stops_on_signal = true;
  p.run = [](RunContext& ctx) -> Json {
    const Scene& s = ctx.scene();
    const auto n = static_cast<std::size_t>(s.integer("walk.particles"));
    const std::int64_t steps = s.integer("walk.steps");
    const double dt = s.real("walk.dt"), gamma = s.real("walk.gamma"), D = s.real("walk.diffusivity");
    std::vector<double> x(n), v(n);
    std::vector<std::uint64_t> crossings(n, 0);
    std::int64_t step = 0;
    if (const Checkpoint* cp = ctx.restart()) {
      x = cp->reals("walk.x");
      v = cp->reals("walk.v");
      crossings = cp->uints("walk.crossings");
      step = cp->integer("walk.step");
    } else {
      auto& fill = ctx.rng().stream("fill");
      for (std::size_t i = 0; i < n; ++i) {
        x[i] = unit_open(fill) - 0.5;
        v[i] = normal(fill);
      }
    }
    auto save = [&] {
      Checkpoint cp;
      cp.put("walk.x", x);
      cp.put("walk.v", v);
      cp.put("walk.crossings", crossings);
      cp.put_int("walk.step", step);
      ctx.save_checkpoint(cp);
    };
    SeriesWriter series(ctx.dir().path(), {{"t", "s"}, {"x_mean", "m"}});
    auto& kick = ctx.rng().stream("kick");
    Progress progress = ctx.progress("walk", static_cast<double>(steps), "steps", static_cast<double>(step));
    for (; step < steps; ++step) {
      if (step == s.integer("control.stop_at")) {
        save();
        return Json{{"stopped_at", step}};
      }
      if (interrupt_signal() != 0) {
        save();
        return Json{{"interrupted_at", step}};
      }
      if (step == s.integer("control.signal_at")) std::raise(SIGTERM);
      if (step == s.integer("control.fail_at"))
        throw NumericalError(fmt::format("walk: blow-up at step {}", step));
      double sum = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        double x_old = x[i];
        v[i] += -gamma * v[i] * dt + std::sqrt(2.0 * D * dt) * normal(kick);
        x[i] += v[i] * dt;
        if ((x_old < 0.0) != (x[i] < 0.0)) ++crossings[i];
        sum += x[i];
      }
      series.append({static_cast<double>(step + 1) * dt, sum / static_cast<double>(n)});
      progress.update(static_cast<double>(step + 1));
    }
    save();
    double v2 = 0.0;
    for (double vi : v) v2 += vi * vi;
    return Json{{"steps", step}, {"v2_mean", v2 / static_cast<double>(n)}};
  };
  return p;
}

}  // namespace mlfb::test

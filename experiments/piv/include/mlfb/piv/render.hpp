#pragma once
/// Rendering DPM particle snapshots into PIV image pairs as a camera sees the front wall of a pseudo-2D
/// bed, with the particles' own per-window mean velocity and granular temperature as ground truth.
///
/// DPM particle snapshot schema (HDF5, SI units; documented in docs/piv.md):
///   /snapshots/<step>/position  (N x 3, float64, m)   x = width, y = depth (front wall at domain_min y), z =
///   up /snapshots/<step>/velocity  (N x 3, float64, m/s) /snapshots/<step>/diameter  (N, float64, m)
///   /snapshots/<step>/species   (N, int32)
///   attributes of /snapshots/<step>: time (s), domain_min (3, m), domain_max (3, m)
///   attribute of /: schema = "mlfb.dpm.snapshot/1"
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mlfb/piv/image.hpp"

namespace mlfb::piv {

/// One particle snapshot of a DPM run.
struct ParticleSnapshot {
  std::string step;                                  ///< group name under /snapshots
  double time = 0.0;                                 ///< simulation time [s]
  std::array<double, 3> domain_min{}, domain_max{};  ///< bed box [m]
  std::vector<std::array<double, 3>> position;       ///< particle centres [m]
  std::vector<std::array<double, 3>> velocity;       ///< particle velocities [m/s]
  std::vector<double> diameter;                      ///< particle diameters [m]
  std::vector<std::int32_t> species;                 ///< species index
};

/// Names of the snapshots in a file, in file order (InputError if the file or /snapshots is missing).
std::vector<std::string> list_snapshots(const std::string& path);
/// Reads snapshot `step` ("" = the last one); InputError naming the file and the missing item.
ParticleSnapshot read_snapshot(const std::string& path, const std::string& step = "");
/// Writes snapshots in the schema above (used by tests and, later, by the DPM).
void write_snapshots(const std::string& path, const std::vector<ParticleSnapshot>& snapshots);

/// Camera and light settings for rendering.
struct RenderSettings {
  double magnification = 2.26e-4;    ///< image scale [m/px] (thesis Table 2.4: 150 mm / 664 px)
  double dt = 1.0 / 545.0;           ///< frame separation [s] (thesis Table 2.3 frame rate 545 Hz)
  double exposure = 0.0;             ///< exposure time [s] (motion blur; thesis 0.5 ms)
  double depth = 0.0;                ///< visibility depth behind the front wall [m]; 0: one mean diameter
  double image_diameter = 1.0;       ///< particle image diameter d_t / particle diameter in pixels
  double min_weight = 0.05;          ///< particles dimmer than this fraction are not drawn
  int bit_depth = 8;                 ///< 8 or 16
  double peak = 0.75;                ///< peak intensity of a particle at the wall [fraction of full scale]
  double noise = 0.0;                ///< additive noise [fraction of full scale]
  double material_density = 2526.0;  ///< particle density for the mass [kg/m^3]; 0: theta per unit mass
  std::uint64_t seed = 1;            ///< noise seed
  int window = 64;                   ///< truth grid: window side [px]
  double overlap = 0.5;              ///< truth grid: overlap
};

/// The particles' own statistics in one window (weights: squared depth weight, as each particle enters
/// the correlation peak with the product of its intensities in both frames).
struct WindowTruth {
  double x = 0, y = 0;          ///< window centre [px]
  long count = 0;               ///< drawn particles with their frame-A centre in the window
  double dx = 0, dy = 0;        ///< weighted mean displacement [px] (y grows downwards)
  double var_x = 0, var_y = 0;  ///< weighted displacement variance [px^2]
  /// Weighted excess kurtosis of the displacements, m4 / m2^2 - 3 (0 for a Gaussian; large where a few
  /// fast particles carry the variance, which a Gaussian peak fit does not see).
  double kurt_x = 0, kurt_y = 0;
  double u = 0, v = 0;                         ///< weighted mean velocity in image axes [m/s]
  double theta_x = 0, theta_y = 0, theta = 0;  ///< m <v'^2> per axis and their mean [J or m^2/s^2]
};

/// A rendered pair with its ground truth.
struct RenderedPair {
  Image a, b;                      ///< frames at t and t + dt
  int nx = 0, ny = 0, step = 0;    ///< truth grid
  std::vector<WindowTruth> truth;  ///< nx*ny, row-major
  long drawn = 0;                  ///< particles drawn
  double mass = 0;                 ///< mean particle mass used [kg] (0: per unit mass)
};

/// Checks render settings (InputError naming the option).
void check_render(const RenderSettings& s);
/// Renders a snapshot (frame B from the positions advanced by velocity * dt).
RenderedPair render_snapshot(const ParticleSnapshot& snap, const RenderSettings& s);

}  // namespace mlfb::piv

namespace mlfb::piv {

/// Settings of a synthetic bed snapshot with a known particle velocity distribution (for testing the
/// rendering and PIV against the particles, before DPM snapshots exist).
struct TestBedSettings {
  double width = 0.15, height = 0.15, depth = 0.015;  ///< box [m] (x width, y depth, z height)
  double diameter = 2.5e-3;                           ///< particle diameter [m]
  double coverage = 0.45;                             ///< area fraction of the front layer (non-overlapping)
  double u_rise = 0.1;                                ///< uniform upward velocity [m/s]
  double u_swirl = 0.2;                               ///< amplitude of a single circulation cell [m/s]
  double sigma_bottom = 0.04;                         ///< velocity fluctuation std at the bottom [m/s]
  double sigma_top = 0.16;  ///< velocity fluctuation std at the top [m/s] (linear in height)
  double anisotropy = 1.0;  ///< sigma_z / sigma_x
  std::uint64_t seed = 7;   ///< random seed
};

/// A snapshot of one front layer of particles plus a hidden second layer (one diameter behind) with mean
/// velocity u = (-u_swirl sin(pi x/W) cos(pi z/H) ... ) and Gaussian fluctuations of known std.
ParticleSnapshot make_test_bed(const TestBedSettings& s);

}  // namespace mlfb::piv

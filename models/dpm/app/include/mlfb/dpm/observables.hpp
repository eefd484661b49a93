#pragma once
/// Observables of a DPM run as pure functions of the particles and the porosity field, so that they
/// can be tested against analytic cases on their own (docs/dpm.md lists which definition each output
/// uses). Coordinates as in the whole DPM: x = width, y = height, z = depth.
#include <cstddef>
#include <vector>

#include "mlfb/dpm/particles.hpp"

namespace mlfb::dpm {

/// A uniform 2D grid over the x-y plane of the bed, one cell over the depth (pseudo-2D, thesis ch. 3).
struct PlaneGrid {
  int nx = 1, ny = 1;         ///< cells over the width (x) and height (y)
  double x0 = 0.0, y0 = 0.0;  ///< [m] lower corner
  double dx = 1.0, dy = 1.0;  ///< [m] cell size
  double depth = 1.0;         ///< [m] bed depth (z), the cell depth
  std::size_t cells() const { return static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny); }
  /// Cell of a point (clamped to the grid), index i + nx * j.
  std::size_t cell_of(double x, double y) const;
};

/// Porosity per cell (index i + nx * j) from the particle volumes assigned to the cell of their
/// centre: eps = 1 - sum V_p / (dx dy depth) (thesis 3.2: cell-volume averaging, pseudo-2D beds one
/// cell deep). Values may go below 0 only for cells smaller than a particle (not clipped).
std::vector<double> porosity_field(const Particles& p, const PlaneGrid& g);

/// Mean centre height of all particles, weighted by particle volume [m].
double mean_height(const Particles& p);

/// Mean centre height of the particles of each species (n_species entries; NaN for an empty one) [m].
std::vector<double> mean_height_by_species(const Particles& p, int n_species);

/// Bed porosity from the mean height: a bed of uniform porosity on the distributor (y = y_floor) has
/// its surface at H = 2 (<y> - y_floor), so eps = 1 - V_particles / (width depth H).
double bed_porosity(const Particles& p, double y_floor, double width, double depth);

/// Relative segregation of a binary mixture, thesis eqs. 5.1-5.2 (Goldschmidt et al. 2003):
/// s = (S - 1) / (S_max - 1), S = <h_small> / <h_large>, S_max = (2 - x_small) / (1 - x_small), heights
/// measured from the distributor, x_small the volume fraction of the small species.
/// s = 0 for a perfectly mixed bed, s = 1 for the small particles in a layer on top of the large.
double relative_segregation(double h_small, double h_large, double x_small);

/// Relative segregation of the particles (species `small` versus `large`, heights above y_floor).
double relative_segregation(const Particles& p, int small, int large, double y_floor);

/// Granular temperature per cell.
struct CellTheta {
  std::vector<double> theta;  ///< [m2/s2] thesis eq. 3.14: (1/3) <C . C>, C = c - <c>_cell (3D)
  std::vector<double>
      theta_2d;                ///< [m2/s2] eqs. 2.14-2.18 per unit mass: (<C_x^2> + <C_y^2>) / 2 (PIV plane)
  std::vector<double> u_mean;  ///< [m/s] mass-weighted mean velocity of the cell, 3 per cell
  std::vector<int> count;      ///< particles in the cell
};

/// Cell granular temperatures: averages over the particles whose centres lie in each cell, with
/// mass-weighted means (<x> = sum m x / sum m); cells with fewer than `min_count` particles get 0.
CellTheta granular_temperature_cells(const Particles& p, const PlaneGrid& g, int min_count = 2);

/// Bed-averaged granular temperature per species.
struct SpeciesTheta {
  std::vector<double> theta_n;         ///< [J] thesis eq. 4.8: theta_n = (1/3) m_n <C_n^2>, per species
  std::vector<double> theta_n_per_kg;  ///< [m2/s2] (1/3) <C_n^2> (eq. 3.14 restricted to species n)
  double theta_s = 0.0;    ///< [J] mixture granular temperature, thesis eq. 4.9 (number-weighted theta_n)
  std::vector<int> count;  ///< particles per species
};

/// Per-species granular temperature, with C_n = c - u_s(cell): the fluctuation about the mixture
/// (mass-weighted) mean velocity of the particle's cell (thesis eqs. 4.7-4.9).
SpeciesTheta granular_temperature_species(const Particles& p, const PlaneGrid& g, int n_species);

/// One bubble: a connected region of cells with porosity above the threshold.
struct Bubble {
  double area = 0.0;           ///< [m2] cell area sum
  double diameter = 0.0;       ///< [m] equivalent diameter sqrt(4 A / pi)
  double x = 0.0, y = 0.0;     ///< [m] centroid
  double width = 0.0;          ///< [m] extent in x (cells spanned times dx)
  double height = 0.0;         ///< [m] extent in y
  double aspect_ratio = 0.0;   ///< [-] height / width
  int cells = 0;               ///< cells in the region
  double rise_velocity = 0.0;  ///< [m/s] from tracking (0 when not tracked)
  int track = -1;              ///< track id (-1 when not tracked)
};

/// Bubbles of a porosity field (index i + nx * j): 4-connected components of cells with
/// eps > threshold, of at least min_cells cells; components touching the top row are the freeboard
/// (or an erupting bubble) and are left out. Sorted by decreasing area.
std::vector<Bubble> find_bubbles(const std::vector<double>& eps, const PlaneGrid& g, double threshold,
                                 int min_cells = 2);

/// Tracks bubbles between outputs by nearest centroid (within max_distance), giving rise velocities.
/// The rise velocity is the least-squares slope of the centroid height over the track's samples of the
/// last `window` seconds (at least the previous one): the centroid of a region of whole cells jumps
/// when a cell joins or leaves it, so a two-point difference over one output interval is noise of
/// order dy / (n_cells dt); the slope over N samples spanning W reduces it by about sqrt(12 / N) dt / W
/// and refers to the middle of the window (a lag of W / 2).
class BubbleTracker {
 public:
  /// `max_distance` [m]: the largest centroid displacement between two outputs of one bubble;
  /// `window` [s]: span of the rise-velocity fit (0: the last two samples).
  explicit BubbleTracker(double max_distance, double window = 0.0)
      : max_distance_(max_distance), window_(window) {}
  /// Matches `bubbles` at `time` to the previous set; sets track and rise_velocity.
  void update(std::vector<Bubble>& bubbles, double time);
  /// State for restart: previous time, next track id and the previous bubbles (x, y, track).
  std::vector<double> state() const;
  /// Restores state() (the fit history restarts from the previous positions; see set_history()).
  void set_state(const std::vector<double>& s);
  /// The samples of the rise-velocity fit for restart: (track, t, y) per sample.
  std::vector<double> history() const;
  /// Restores history(); call after set_state().
  void set_history(const std::vector<double>& h);

 private:
  struct Sample {
    int track;
    double t, y;
  };
  double max_distance_;
  double window_;
  double t_prev_ = 0.0;
  int next_track_ = 0;
  std::vector<Bubble> prev_;
  std::vector<Sample> history_;  // samples of the current tracks within the window, in time order
};

/// Drift of a tagged layer (thesis 3.6.2: an under-layer of coloured particles, otherwise identical,
/// whose interface with the upper layer is deformed by a rising bubble).
struct LayerDrift {
  double fraction_above = 0.0;      ///< [-] tagged particles above the initial interface height
  double mean_displacement = 0.0;   ///< [m] mean height of tagged particles minus its initial value
  double peak_height = 0.0;         ///< [m] interface height in the central column band (highest)
  std::vector<double> profile;      ///< [m] per x-column: interface height (tagged fraction 1/2)
  std::vector<double> profile_top;  ///< [m] per x-column: top of the highest tagged particle
};

/// The drift of the particles with `tag` that started below `interface_height` with mean height
/// `initial_mean` [m]; `columns` x-columns over [x0, x0 + width]; the central band is the middle
/// column (or two). The interface of a column is where the tagged fraction of its particles,
/// counted in height bins of two largest diameters, first falls below 1/2 going up from the
/// distributor (linear between bin centres; empty bins are skipped), so that particles tossed into a
/// bubble or the freeboard do not move it; `profile_top` keeps the highest tagged particle.
LayerDrift layer_drift(const Particles& p, int tag, double interface_height, double initial_mean, double x0,
                       double width, int columns);

/// u_mf by the thesis height criterion (section 5.2): during a linear velocity ramp the first
/// superficial velocity at which the mean particle height departs from its packed value h(u[0]) by
/// more than `departure` (relative; thesis 0.05% = 5e-4), linearly interpolated between samples.
/// NaN if it never departs.
double umf_height_criterion(const std::vector<double>& u, const std::vector<double>& h, double departure);

/// Result of the pressure-drop criterion.
struct UmfPressure {
  double u_mf = 0.0;     ///< [m/s] intersection of the fixed-bed curve with the plateau (NaN if none)
  double plateau = 0.0;  ///< [Pa] plateau pressure drop (median over the upper quarter of the ramp)
  double a = 0.0;        ///< [Pa s/m] fixed-bed curve dp = a u + b u^2 (Ergun form, least squares)
  double b = 0.0;        ///< [Pa s2/m2]
};

/// u_mf from the bed pressure drop versus superficial velocity (increasing ramp): plateau = median dp
/// of the samples in the upper quarter of the velocity range; fixed bed = least-squares fit
/// dp = a u + b u^2 (the form of the Ergun equation) of the samples before dp first reaches
/// plateau_fraction * plateau (later dips of a slugging bed are not fixed bed); u_mf where the
/// fixed-bed curve reaches the plateau.
UmfPressure umf_pressure_plateau(const std::vector<double>& u, const std::vector<double>& dp,
                                 double plateau_fraction = 0.8);

/// u_mf where the fixed-bed curve of `fit` (dp = a u + b u^2) reaches dp_mf [Pa], e.g. the buoyant bed
/// weight per area W/A (1 - rho_g/rho_p) (Kunii & Levenspiel 1991, ch. 3); NaN without a fit (b <= 0).
double umf_at_pressure(const UmfPressure& fit, double dp_mf);

}  // namespace mlfb::dpm

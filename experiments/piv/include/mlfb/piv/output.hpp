#pragma once
/// Outputs of a PIV analysis: summary.json, fields.h5 + fields.xdmf (ParaView), windows.csv and a PNG map
/// of the velocity vectors over the granular temperature (like thesis Figures 2.17-2.26).
#include <string>

#include <nlohmann/json.hpp>

#include "mlfb/piv/correlate.hpp"

namespace mlfb::piv {

/// Ordered JSON as used by mlfb.
using Json = nlohmann::ordered_json;

/// The summary of a field: settings, means over valid windows (dx_px, dy_px, sigma_d2_x_px2,
/// sigma_d2_y_px2, theta, ...) and the counts of valid and rejected windows.
Json summary_json(const PivField& field);

/// Creates `dir` (refusing an existing non-empty one unless `force`) and writes summary.json (with
/// `meta` merged in), fields.h5, fields.xdmf, windows.csv and plots/theta_velocity.png. Each file is
/// written to a temporary name and renamed.
void write_analysis(const std::string& dir, const PivField& field, const Json& meta, bool force);

/// Prepares an output directory: creates it, or refuses a non-empty one without `force`.
void prepare_output_dir(const std::string& dir, bool force);

/// Writes `text` to `path` through a temporary file and a rename.
void write_text_atomic(const std::string& path, const std::string& text);

/// Renders the map: windows coloured by theta (valid ones), rejected windows grey with a cross, velocity
/// vectors in white; `width` x `height` is the image size in pixels.
void write_theta_map(const std::string& path, const PivField& field, int width, int height);

/// Map of a per-window relative bias (e.g. PIV theta / true theta - 1), one block of step x step px per
/// window: blue (-`range`) through white (0) to red (+`range`), windows with a NaN value grey; a colour bar
/// of the same scale along the bottom 6 rows. `bias` has one value per window of `field`.
void write_bias_map(const std::string& path, const PivField& field, const std::vector<double>& bias,
                    double range);

}  // namespace mlfb::piv

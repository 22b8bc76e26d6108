// Transfer functions and the tables a driver builds from them.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "golden/arith/arith.h"
#include "golden/scene/scene.h"

namespace vpsim {

// Non-associated RGBA of a piecewise-linear transfer function at normalised
// value x (clamped to the first/last point), in double precision.
std::array<double, 4> evaluate_tf(const std::vector<TfPoint>& points, double x);

// Reads a table file: `size` rows of "r g b a" in [0, 1] (blank lines and
// lines starting with # ignored). Throws InputError naming file and line.
std::vector<std::array<double, 4>> read_tf_table_file(const std::string& path, int size);

// The classification table: `size` entries at normalised values n/(size-1),
// opacity-corrected α' = 1 - (1 - α)^exponent (exponent = Δ/Δ0; 1 = off) and
// stored as associated colour (α' r, α' g, α' b, α').
std::vector<arith::Rgba> build_classification_table(const std::vector<std::array<double, 4>>& rgba,
                                                    double exponent);
std::vector<std::array<double, 4>> sample_tf(const std::vector<TfPoint>& points, int size);

// Preintegrated table (Engel 2001) of size x size entries, [back][front],
// over normalised values n/(size-1), for a segment of length `exponent` in
// units of Δ0, by numerical integration of the emission–absorption integral
// along a linear segment of the transfer function (absorption τ = -ln(1-α)).
std::vector<arith::Rgba> build_preintegration_table(const std::vector<TfPoint>& points, int size,
                                                    double exponent);

// Gradient-magnitude table over |∇| in [0, g_max] (g_max = last point), 256 entries.
inline constexpr int kGmTableSize = 256;
std::vector<float> build_gm_table(const std::vector<std::array<double, 2>>& points);

}  // namespace vpsim

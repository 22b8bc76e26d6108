// Transfer functions and the tables the driver builds from them. Everything is
// computed in double and rounded to float once, when stored in a table.
#include "golden/arith/transfer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include <tbb/parallel_for.h>

#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/quote.h"

namespace vpsim {

namespace {

// Where x falls among points sorted by key(p): the segment [lo, hi] and the
// weight of hi; clamped to the end points outside (and for NaN). Repeated
// keys make a step, which takes the value of the later point (right-continuous).
struct Segment {
  size_t lo = 0, hi = 0;
  double w = 0;
};
template <typename P, typename Key>
Segment locate(const std::vector<P>& p, double x, Key key) {
  VPSIM_CHECK(!p.empty());
  if (!(x > key(p.front()))) return {0, 0, 0};
  if (x >= key(p.back())) return {p.size() - 1, p.size() - 1, 0};
  // The first point with key > x; it exists and is not the first.
  const size_t hi = size_t(std::partition_point(p.begin(), p.end(), [&](const P& q) { return !(key(q) > x); }) - p.begin());
  const size_t lo = hi - 1;  // key(lo) <= x < key(hi), so the width is > 0
  return {lo, hi, (x - key(p[lo])) / (key(p[hi]) - key(p[lo]))};
}

double lerp(double a, double b, double w) { return a + w * (b - a); }

// Opacity correction for a sample standing for `exponent` reference spacings.
// Exponent 1 returns α itself, so "correction off" is exactly the identity.
double corrected_alpha(double a, double exponent) { return exponent == 1.0 ? a : 1.0 - std::pow(1.0 - a, exponent); }

arith::Rgba associated(double r, double g, double b, double a) {
  return {float(r * a), float(g * a), float(b * a), float(a)};
}

// Absorption per Δ0 of a sample with opacity α per Δ0 is τ = -ln(1 - α),
// with the transmittance y = 1 - α clamped to >= kMinTransmittance so that
// a fully opaque TF region has a large but finite absorption.
constexpr double kMinTransmittance = 1e-6;
double absorption(double a) { return -std::log(std::max(1.0 - a, kMinTransmittance)); }

// Mean of τ over an interval on which y goes linearly from y0 to y1, in
// closed form (∫ -ln y dy = y - y ln y): near α = 1, τ has a log singularity
// that a midpoint rule underestimates by percents.
double mean_absorption(double y0, double y1) {
  const double tau_max = -std::log(kMinTransmittance);
  if (y0 > y1) std::swap(y0, y1);  // the mean does not depend on direction
  if (y1 <= kMinTransmittance) return tau_max;
  double clamped = 0;  // fraction of the interval where the clamp holds
  if (y0 < kMinTransmittance) {
    clamped = (kMinTransmittance - y0) / (y1 - y0);
    y0 = kMinTransmittance;
  }
  const auto antiderivative = [](double y) { return y - y * std::log(y); };
  // Nearly constant y: the midpoint is exact to ~(Δy/y)², the closed form
  // would cancel.
  const double mean = y1 - y0 <= 1e-4 * y1 ? -std::log(0.5 * (y0 + y1))
                                           : (antiderivative(y1) - antiderivative(y0)) / (y1 - y0);
  return clamped * tau_max + (1 - clamped) * mean;
}

[[noreturn]] void table_error(const std::string& path, int line, const std::string& what) {
  fail_input(quote_input(path) + ":" + std::to_string(line) + ": " + what);
}

}  // namespace

std::array<double, 4> evaluate_tf(const std::vector<TfPoint>& points, double x) {
  const Segment s = locate(points, x, [](const TfPoint& p) { return p.value; });
  const TfPoint &a = points[s.lo], &b = points[s.hi];
  return {lerp(a.r, b.r, s.w), lerp(a.g, b.g, s.w), lerp(a.b, b.b, s.w), lerp(a.a, b.a, s.w)};
}

std::vector<std::array<double, 4>> sample_tf(const std::vector<TfPoint>& points, int size) {
  VPSIM_CHECK_GE(size, 2);
  std::vector<std::array<double, 4>> out(size);
  for (int n = 0; n < size; ++n) out[size_t(n)] = evaluate_tf(points, double(n) / double(size - 1));
  return out;
}

// The file's contents are never quoted, only numbers it holds: a table
// file named by mistake (/etc/passwd) must not print its lines.
std::vector<std::array<double, 4>> read_tf_table_file(const std::string& path, int size) {
  const std::string text = read_input_file(path, path, kMaxTextFileBytes, "table files");
  if (text.find('\0') != std::string::npos)
    fail_input(quote_input(path) + ": not a text file (it holds a NUL byte); expected rows of \"r g b a\"");
  std::istringstream in(text);
  std::vector<std::array<double, 4>> rows;
  std::string row_text;
  int line = 0;
  static const char* const kOrdinal[] = {"1st", "2nd", "3rd", "4th"};
  while (std::getline(in, row_text)) {
    ++line;
    row_text = row_text.substr(0, row_text.find('#'));
    std::istringstream tokens(row_text);
    std::array<double, 4> row{};
    int count = 0;
    for (std::string tok; tokens >> tok; ++count) {
      if (count == 4) table_error(path, line, "more than 4 numbers in a row (expected \"r g b a\")");
      const char* first = tok.data() + (tok[0] == '+' ? 1 : 0);
      const char* last = tok.data() + tok.size();
      double x = 0;
      const auto [end, ec] = std::from_chars(first, last, x);
      const std::string which = std::string("the ") + kOrdinal[count] + " value";
      if (end != last || (ec != std::errc() && ec != std::errc::result_out_of_range))
        table_error(path, line, which + " is not a number (expected \"r g b a\", each in [0, 1])");
      if (ec == std::errc::result_out_of_range) table_error(path, line, which + ", " + tok + ", is outside [0, 1]");
      if (std::isnan(x)) table_error(path, line, "NaN is not a valid table value");
      if (!(x >= 0.0 && x <= 1.0)) table_error(path, line, which + ", " + tok + ", is outside [0, 1]");
      row[size_t(count)] = x;
    }
    if (count == 0) continue;  // blank or comment-only line
    if (count != 4) table_error(path, line, "expected 4 numbers \"r g b a\", found " + std::to_string(count));
    if (int(rows.size()) == size) table_error(path, line, "more than the expected " + std::to_string(size) + " rows");
    rows.push_back(row);
  }
  if (int(rows.size()) != size) {
    table_error(path, std::max(line, 1),
                "expected " + std::to_string(size) + " rows, found " + std::to_string(rows.size()) + " at end of file");
  }
  return rows;
}

std::vector<arith::Rgba> build_classification_table(const std::vector<std::array<double, 4>>& rgba,
                                                    double exponent) {
  VPSIM_CHECK(std::isfinite(exponent) && exponent > 0.0);
  std::vector<arith::Rgba> out;
  out.reserve(rgba.size());
  for (const auto& c : rgba) out.push_back(associated(c[0], c[1], c[2], corrected_alpha(c[3], exponent)));
  return out;
}

// Preintegration. The entries sit at values n/(size-1), so every segment
// between two entries is a whole number of cells of a grid of r cells per
// table interval. The emission-absorption integral along a segment is a
// front-to-back walk over those cells, each a homogeneous slab:
//   per cell c: mean absorption D_c (per Δ0), exact for the piecewise-linear
//   TF, and the absorption-weighted colour col_c = ∫τ rgb / ∫τ, both over
//   pieces split at the TF's control points, so a feature narrower than a
//   cell keeps its full optical depth and a colour step its colour;
//   a segment of length L over k table intervals crosses k r cells, each of
//   length h = L/(k r): transmittance P_c = exp(-D_c h), and
//   C += T col_c (1 - P_c), T *= P_c; α = 1 - T.
// The opacity is exact (the total depth is); only colour varying within a
// cell is approximated, second order in the step. Each k walks the grid of a
// pyramid (r = kMaxCellsPerInterval, halved by merging pairs of cells, which
// keeps the depth exact) that gives it at least kMinSteps steps: short
// segments, the common case between neighbouring samples, are resolved as
// finely as long ones, and long ones cost k steps, not k r. P_c depends on k
// alone, so the exponentials cost one per cell per k, not one per step.
// The diagonal (front == back) is the constant-value segment in closed form,
// with the classification table's own formula: exactly its entries.
namespace {

constexpr int kMinSteps = 128;
constexpr int kMaxCellsPerInterval = 128;  // a power of two >= kMinSteps: k = 1 gets kMinSteps

struct Cells {
  std::vector<double> depth;               // D_c: mean τ per Δ0
  std::vector<std::array<double, 3>> col;  // col_c
};

Cells integrate_cells(const std::vector<TfPoint>& points, int m) {
  constexpr int kSubSteps = 8;  // colour weights within one linear piece
  Cells cells{std::vector<double>(m), std::vector<std::array<double, 3>>(m)};
  const auto key = [](const TfPoint& p) { return p.value; };
  size_t p = 0;  // first control point above the current position
  for (int c = 0; c < m; ++c) {
    const double s1 = double(c + 1) / m;
    double a = double(c) / m, depth = 0, er = 0, eg = 0, eb = 0;
    while (a < s1) {
      while (p < points.size() && !(points[p].value > a)) ++p;
      const double b = p < points.size() ? std::min(points[p].value, s1) : s1;
      // The TF is linear on [a, b]: the segment containing its midpoint,
      // extended to the ends (evaluating at a step point would jump).
      const Segment seg = locate(points, 0.5 * (a + b), key);
      const TfPoint &lo = points[seg.lo], &hi = points[seg.hi];
      const auto at = [&](double x) -> std::array<double, 4> {
        const double w = seg.lo == seg.hi ? 0.0 : (x - lo.value) / (hi.value - lo.value);
        return {lerp(lo.r, hi.r, w), lerp(lo.g, hi.g, w), lerp(lo.b, hi.b, w),
                std::clamp(lerp(lo.a, hi.a, w), 0.0, 1.0)};
      };
      const double d = mean_absorption(1.0 - at(a)[3], 1.0 - at(b)[3]) * (b - a);
      double wsum = 0, cr = 0, cg = 0, cb = 0;
      for (int q = 0; q < kSubSteps; ++q) {
        const auto v = at(a + (q + 0.5) * (b - a) / kSubSteps);
        const double w = absorption(v[3]);
        wsum += w;
        cr += w * v[0];
        cg += w * v[1];
        cb += w * v[2];
      }
      if (wsum > 0) {
        er += d * cr / wsum;
        eg += d * cg / wsum;
        eb += d * cb / wsum;
      }
      depth += d;
      a = b;
    }
    cells.depth[size_t(c)] = depth * m;
    if (depth > 0) cells.col[size_t(c)] = {er / depth, eg / depth, eb / depth};
  }
  return cells;
}

// Pairs of cells merged into one: the mean depth, the depth-weighted colour.
Cells merge_pairs(const Cells& fine) {
  const size_t m = fine.depth.size() / 2;
  Cells out{std::vector<double>(m), std::vector<std::array<double, 3>>(m)};
  for (size_t c = 0; c < m; ++c) {
    const double d0 = fine.depth[2 * c], d1 = fine.depth[2 * c + 1];
    out.depth[c] = 0.5 * (d0 + d1);
    if (d0 + d1 > 0) {
      for (size_t ch = 0; ch < 3; ++ch) {
        out.col[c][ch] = (d0 * fine.col[2 * c][ch] + d1 * fine.col[2 * c + 1][ch]) / (d0 + d1);
      }
    }
  }
  return out;
}

}  // namespace

std::vector<arith::Rgba> build_preintegration_table(const std::vector<TfPoint>& points, int size,
                                                    double exponent) {
  VPSIM_CHECK_GE(size, 2);
  VPSIM_CHECK(std::isfinite(exponent) && exponent > 0.0);
  VPSIM_CHECK(!points.empty());
  // levels[j]: kMaxCellsPerInterval >> j cells per table interval.
  std::vector<Cells> levels{integrate_cells(points, (size - 1) * kMaxCellsPerInterval)};
  for (int r = kMaxCellsPerInterval; r > 1; r /= 2) levels.push_back(merge_pairs(levels.back()));

  std::vector<arith::Rgba> table(size_t(size) * size_t(size));
  auto entry = [&](int back, int front) -> arith::Rgba& { return table[size_t(back) * size_t(size) + size_t(front)]; };
  for (int f = 0; f < size; ++f) {
    const auto v = evaluate_tf(points, double(f) / double(size - 1));
    entry(f, f) = associated(v[0], v[1], v[2], corrected_alpha(v[3], exponent));
  }
  // Each k is independent and every entry is written once: deterministic
  // under any thread schedule.
  tbb::parallel_for(1, size, [&](int k) {
    int r = kMaxCellsPerInterval, level = 0;
    while (r > 1 && k * (r / 2) >= kMinSteps) r /= 2, ++level;
    const Cells& cells = levels[size_t(level)];
    const double h = exponent / double(k * r);
    // Per cell: transmittance and its complement, the latter by expm1 so that
    // faint cells keep their relative precision.
    std::vector<double> trans(cells.depth.size()), absorbed(cells.depth.size());
    for (size_t c = 0; c < trans.size(); ++c) {
      trans[c] = std::exp(-cells.depth[c] * h);
      absorbed[c] = -std::expm1(-cells.depth[c] * h);
    }
    auto walk = [&](int front, int back) {
      const int dir = back > front ? 1 : -1;
      double t = 1, depth = 0, cr = 0, cg = 0, cb = 0;
      // Cells from the front value toward the back value.
      for (int n = 0, c = front * r - (dir < 0); n < k * r; ++n, c += dir) {
        const double w = t * absorbed[size_t(c)];
        const auto& rgb = cells.col[size_t(c)];
        cr += w * rgb[0];
        cg += w * rgb[1];
        cb += w * rgb[2];
        t *= trans[size_t(c)];
        depth += cells.depth[size_t(c)];
      }
      entry(back, front) = {float(cr), float(cg), float(cb), float(-std::expm1(-depth * h))};
    };
    for (int f = 0; f + k < size; ++f) {
      walk(f, f + k);
      walk(f + k, f);
    }
  });
  return table;
}

std::vector<float> build_gm_table(const std::vector<std::array<double, 2>>& points) {
  VPSIM_CHECK(!points.empty());
  const double g_max = points.back()[0];
  std::vector<float> out(kGmTableSize);
  for (int n = 0; n < kGmTableSize; ++n) {
    const double g = g_max * double(n) / double(kGmTableSize - 1);
    const Segment s = locate(points, g, [](const std::array<double, 2>& p) { return p[0]; });
    out[size_t(n)] = float(lerp(points[s.lo][1], points[s.hi][1], s.w));
  }
  return out;
}

}  // namespace vpsim

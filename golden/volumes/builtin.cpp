// Built-in test signals. Density signals (Marschner-Lobb, Shepp-Logan,
// sphere, shell) are sampled on [-1, 1]^3 and quantized with the shared
// conversion rule; integer signals (ramp, constant, noise) set voxels
// directly so tests can rely on exact values.
#include "golden/volumes/builtin.h"

#include <algorithm>
#include <cmath>
#include <array>
#include <vector>
#include <numbers>
#include <sstream>

#include "golden/input/errors.h"
#include "golden/volumes/volume_readers.h"

namespace vpsim {
namespace {

using detail::fail_volume;

constexpr std::string_view kPrefix = "builtin:";
constexpr int kDefaultSize = 41;  // the classic Marschner-Lobb sampling; odd, so 0 is a voxel centre

// The spec's key=value pairs, looked up by the generators.
class Params {
 public:
  Params(std::string spec, detail::Query query) : spec_(std::move(spec)), query_(std::move(query)) {}
  const std::string& spec() const { return spec_; }
  const std::string* find(const std::string& key) const {
    for (const auto& [k, v] : query_)
      if (k == key) return &v;
    return nullptr;
  }
  double real(const std::string& key, double fallback) const {
    const std::string* v = find(key);
    return v ? detail::parse_double(spec_, key, *v) : fallback;
  }
  int64_t integer(const std::string& key, int64_t fallback) const {
    const std::string* v = find(key);
    return v ? detail::parse_int(spec_, key, *v) : fallback;
  }
  const detail::Query& all() const { return query_; }

 private:
  std::string spec_;
  detail::Query query_;
};

// Coordinate of voxel i of n on [-1, 1].
double coord(int i, int n) { return -1.0 + 2.0 * double(i) / double(n - 1); }

// v = round(clamp(rho(x, y, z), 0, 1) * max_value): the conversion rule with
// window [0, 1]. A template, not a std::function: rho runs once per voxel.
template <class Density>
void fill_density(Volume& vol, const Density& rho) {
  const uint32_t max = vol.max_value();
  std::array<std::vector<double>, 3> at;  // the coordinates along each axis
  for (int a = 0; a < 3; ++a)
    for (int i = 0; i < vol.dims[size_t(a)]; ++i) at[size_t(a)].push_back(coord(i, vol.dims[size_t(a)]));
  for (int k = 0; k < vol.dims[2]; ++k)
    for (int j = 0; j < vol.dims[1]; ++j)
      for (int i = 0; i < vol.dims[0]; ++i)
        vol.voxels[vol.index(i, j, k)] =
            convert_to_voxel(rho(at[0][size_t(i)], at[1][size_t(j)], at[2][size_t(k)]), 0.0, 1.0, max);
}

// ---- Marschner-Lobb ----------------------------------------------------

void marschner_lobb(const Params& p, Volume& vol) {
  const double fm = p.real("fm", 6.0), alpha = p.real("alpha", 0.25);
  if (alpha < 0.0) fail_volume(p.spec(), "alpha must be >= 0");
  constexpr double pi = std::numbers::pi;
  fill_density(vol, [=](double x, double y, double z) {
    double r = std::sqrt(x * x + y * y);
    return (1.0 - std::sin(pi * z / 2.0) + alpha * (1.0 + std::cos(2.0 * pi * fm * std::cos(pi * r / 2.0)))) /
           (2.0 * (1.0 + alpha));
  });
}

// ---- Shepp-Logan -------------------------------------------------------

struct Ellipsoid {
  double density;              // added inside
  double a, b, c;              // semi-axes along the (rotated) x, y, z
  double x0, y0, z0;           // centre
  double phi, theta, psi;      // z-x-z Euler angles of the axes, degrees
};

// The 3D modified Shepp-Logan phantom: the ellipsoids of Kak & Slaney,
// "Principles of Computerized Tomographic Imaging" (1988), 3D head phantom,
// with the higher-contrast densities of P. Toft, "The Radon Transform" (PhD
// thesis, 1996), as tabulated in M. Schabel's phantom3d "modified
// shepp-logan" table.
constexpr Ellipsoid kSheppLogan[] = {
    {1.0, 0.6900, 0.920, 0.810, 0.00, 0.0000, 0.00, 0, 0, 0},
    {-0.8, 0.6624, 0.874, 0.780, 0.00, -0.0184, 0.00, 0, 0, 0},
    {-0.2, 0.1100, 0.310, 0.220, 0.22, 0.0000, 0.00, -18, 0, 10},
    {-0.2, 0.1600, 0.410, 0.280, -0.22, 0.0000, 0.00, 18, 0, 10},
    {0.1, 0.2100, 0.250, 0.410, 0.00, 0.3500, -0.15, 0, 0, 0},
    {0.1, 0.0460, 0.046, 0.050, 0.00, 0.1000, 0.25, 0, 0, 0},
    {0.1, 0.0460, 0.046, 0.050, 0.00, -0.1000, 0.25, 0, 0, 0},
    {0.1, 0.0460, 0.023, 0.050, -0.08, -0.6050, 0.00, 0, 0, 0},
    {0.1, 0.0230, 0.023, 0.020, 0.00, -0.6060, 0.00, 0, 0, 0},
    {0.1, 0.0230, 0.046, 0.020, 0.06, -0.6050, 0.00, 0, 0, 0},
};

using Mat3 = std::array<std::array<double, 3>, 3>;

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 m{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) m[r][c] += a[r][k] * b[k][c];
  return m;
}

// Rotation by `degrees` about axis z (axis = 2) or x (axis = 0).
Mat3 rotation(int axis, double degrees) {
  double t = degrees * std::numbers::pi / 180.0, c = std::cos(t), s = std::sin(t);
  if (axis == 2) return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
  return {{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
}

// An ellipsoid ready for point tests: q = to_axes * (p - centre).
struct PlacedEllipsoid {
  Ellipsoid e;
  Mat3 to_axes;
};

PlacedEllipsoid place(const Ellipsoid& e) {
  // The axes are rotated by R = Rz(phi) Rx(theta) Rz(psi); points need R^-1.
  Mat3 inverse = multiply(multiply(rotation(2, -e.psi), rotation(0, -e.theta)), rotation(2, -e.phi));
  return {e, inverse};
}

bool inside(const PlacedEllipsoid& p, double x, double y, double z) {
  const double d[3] = {x - p.e.x0, y - p.e.y0, z - p.e.z0};
  // A point farther than the longest semi-axis along any axis is outside (the
  // sum below is >= |d|^2 / reach^2); the margin keeps this exact under the
  // sum's rounding, so it only saves time.
  const double reach = std::max({p.e.a, p.e.b, p.e.c}) * 1.001;
  if (std::abs(d[0]) > reach || std::abs(d[1]) > reach || std::abs(d[2]) > reach) return false;
  const double axes[3] = {p.e.a, p.e.b, p.e.c};
  double sum = 0.0;
  for (int r = 0; r < 3; ++r) {
    double q = (p.to_axes[r][0] * d[0] + p.to_axes[r][1] * d[1] + p.to_axes[r][2] * d[2]) / axes[r];
    sum += q * q;
  }
  return sum <= 1.0;
}

void shepp_logan(const Params&, Volume& vol) {
  std::vector<PlacedEllipsoid> placed;
  for (const Ellipsoid& e : kSheppLogan) placed.push_back(place(e));
  fill_density(vol, [&](double x, double y, double z) {
    double rho = 0.0;
    for (const PlacedEllipsoid& p : placed)
      if (inside(p, x, y, z)) rho += p.e.density;
    return rho;
  });
}

// ---- sphere and shell -------------------------------------------------

double distance(double x, double y, double z, const std::array<double, 3>& c) {
  return std::sqrt((x - c[0]) * (x - c[0]) + (y - c[1]) * (y - c[1]) + (z - c[2]) * (z - c[2]));
}

std::array<double, 3> centre(const Params& p) { return {p.real("cx", 0.0), p.real("cy", 0.0), p.real("cz", 0.0)}; }

void sphere(const Params& p, Volume& vol) {
  const double value = p.real("value", 1.0), r = p.real("r", 0.6);
  const auto c = centre(p);
  if (r < 0.0) fail_volume(p.spec(), "r must be >= 0");
  fill_density(vol, [&](double x, double y, double z) {
    return distance(x, y, z, c) <= r ? value : 0.0;
  });
}

void shell(const Params& p, Volume& vol) {
  const double value = p.real("value", 1.0), r0 = p.real("r0", 0.4), r1 = p.real("r1", 0.6);
  const auto c = centre(p);
  if (r0 < 0.0 || r1 < r0) fail_volume(p.spec(), "shell needs 0 <= r0 <= r1");
  fill_density(vol, [&](double x, double y, double z) {
    double d = distance(x, y, z, c);
    return d >= r0 && d <= r1 ? value : 0.0;
  });
}

// ---- integer signals ---------------------------------------------------

void ramp(const Params& p, Volume& vol) {
  const int64_t c0 = p.integer("c0", 0), g[3] = {p.integer("gx", 1), p.integer("gy", 2), p.integer("gz", 3)};
  // Extremes are at the corners; doubles are exact well past 65535, so they
  // decide the range check without overflow.
  double lo = double(c0), hi = double(c0);
  for (int a = 0; a < 3; ++a) {
    double span = double(g[a]) * double(vol.dims[a] - 1);
    lo += std::min(0.0, span);
    hi += std::max(0.0, span);
  }
  if (lo < 0.0 || hi > double(vol.max_value())) {
    std::ostringstream s;
    s << "ramp c0 + gx*i + gy*j + gz*k with c0=" << c0 << " gx=" << g[0] << " gy=" << g[1] << " gz=" << g[2]
      << " spans [" << lo << ", " << hi << "], outside [0, " << vol.max_value() << "] for bits=" << vol.bits
      << "; change c0=, gx=, gy=, gz=, n= or bits=";
    fail_volume(p.spec(), s.str());
  }
  for (int k = 0; k < vol.dims[2]; ++k)
    for (int j = 0; j < vol.dims[1]; ++j)
      for (int i = 0; i < vol.dims[0]; ++i)
        vol.voxels[vol.index(i, j, k)] = uint16_t(c0 + g[0] * i + g[1] * j + g[2] * k);
}

void constant(const Params& p, Volume& vol) {
  int64_t value = p.integer("value", vol.max_value());
  if (value < 0 || value > int64_t(vol.max_value()))
    fail_volume(p.spec(), "value=" + std::to_string(value) + " is outside [0, " + std::to_string(vol.max_value()) +
                              "] for bits=" + std::to_string(vol.bits));
  std::fill(vol.voxels.begin(), vol.voxels.end(), uint16_t(value));
}

// splitmix64 (Steele, Lea & Flood 2014): fixed integer arithmetic, so the
// same seed gives the same volume on every platform and compiler.
uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

void noise(const Params& p, Volume& vol) {
  int64_t seed = p.integer("seed", 1);
  if (seed < 0) fail_volume(p.spec(), "seed must be >= 0");
  uint64_t state = uint64_t(seed);
  // max_value + 1 is a power of two, so the top bits are exactly uniform.
  for (uint16_t& v : vol.voxels) v = uint16_t(splitmix64(state) >> (64 - vol.bits));
}

// ---- the table ---------------------------------------------------------

struct Builtin {
  const char* name;
  std::vector<std::string> keys;  // besides the common n, dims, bits, spacing
  const char* help;
  void (*generate)(const Params&, Volume&);
};

const std::vector<Builtin>& builtins() {
  static const std::vector<Builtin> table = {
      {"marschner-lobb", {"fm", "alpha"}, "fm=6 alpha=0.25: Marschner-Lobb (1994) reconstruction test signal",
       marschner_lobb},
      {"shepp-logan", {}, "3D modified Shepp-Logan head phantom (Kak & Slaney ellipsoids, Toft densities)",
       shepp_logan},
      {"sphere", {"value", "r", "cx", "cy", "cz"}, "value=1 r=0.6 cx=cy=cz=0: solid ball of density value", sphere},
      {"shell", {"value", "r0", "r1", "cx", "cy", "cz"}, "value=1 r0=0.4 r1=0.6 cx=cy=cz=0: spherical shell", shell},
      {"ramp", {"c0", "gx", "gy", "gz"}, "c0=0 gx=1 gy=2 gz=3: exact integer voxels c0 + gx*i + gy*j + gz*k", ramp},
      {"constant", {"value"}, "value=max_value: every voxel the same integer", constant},
      {"noise", {"seed"}, "seed=1: uniform random voxels in [0, max_value] (splitmix64)", noise},
  };
  return table;
}

const std::vector<std::string> kCommonKeys = {"n", "dims", "bits", "spacing"};

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : " ") + s;
  return out;
}

const Builtin& find_builtin(const std::string& spec, const std::string& name) {
  for (const Builtin& b : builtins())
    if (name == b.name) return b;
  fail_volume(spec, "unknown builtin '" + name + "' (valid: " + join(builtin_names()) + ")");
}

void check_keys(const Params& p, const Builtin& b) {
  std::vector<std::string> valid = kCommonKeys;
  valid.insert(valid.end(), b.keys.begin(), b.keys.end());
  for (const auto& [key, value] : p.all())
    if (std::find(valid.begin(), valid.end(), key) == valid.end())
      fail_volume(p.spec(), "unknown key '" + key + "' for builtin " + b.name + " (valid: " + join(valid) + ")");
}

// The volume's shape from the common keys, before any voxel is generated.
Volume empty_volume(const Params& p, const VolumeLoadOptions& options) {
  const std::string& spec = p.spec();
  if (p.find("n") && p.find("dims")) fail_volume(spec, "give n= or dims=, not both");
  std::array<int64_t, 3> dims{kDefaultSize, kDefaultSize, kDefaultSize};
  if (p.find("n")) dims.fill(p.integer("n", kDefaultSize));
  if (const std::string* d = p.find("dims")) dims = detail::parse_dims(spec, *d);
  Volume vol;
  vol.dims = detail::check_dims(spec, dims, options.max_bytes, 0);
  detail::check_option_bits(spec, options.bits);
  vol.bits = options.bits != 0 ? options.bits : 8;
  if (const std::string* b = p.find("bits")) vol.bits = detail::parse_bits(spec, *b);
  if (options.spacing) detail::check_spacing(spec, *options.spacing);
  vol.spacing = options.spacing.value_or(std::array<double, 3>{1.0, 1.0, 1.0});
  if (const std::string* s = p.find("spacing")) vol.spacing = detail::parse_spacing(spec, *s);
  vol.voxels.assign(vol.voxel_count(), 0);
  return vol;
}

}  // namespace

bool is_builtin_spec(const std::string& spec) { return spec.rfind(kPrefix, 0) == 0; }

Volume make_builtin(const std::string& spec, const VolumeLoadOptions& options) {
  std::string body = is_builtin_spec(spec) ? spec.substr(kPrefix.size()) : spec;
  size_t q = body.find('?');
  std::string name = body.substr(0, q);
  Params params(spec, q == std::string::npos ? detail::Query{} : detail::parse_query(spec, body.substr(q + 1)));
  const Builtin& b = find_builtin(spec, name);
  check_keys(params, b);

  Volume vol = empty_volume(params, options);
  b.generate(params, vol);
  vol.source = spec;
  vol.source_type = "builtin";
  vol.window = {0.0, double(vol.max_value())};
  auto [lo, hi] = std::minmax_element(vol.voxels.begin(), vol.voxels.end());
  vol.source_range = {double(*lo), double(*hi)};
  return vol;
}

std::vector<std::string> builtin_names() {
  std::vector<std::string> names;
  for (const Builtin& b : builtins()) names.push_back(b.name);
  return names;
}

std::string builtin_help() {
  std::string out;
  for (const Builtin& b : builtins()) out += std::string("builtin:") + b.name + "  " + b.help + "\n";
  out += "common keys: n=41 (cubic) or dims=WxHxD, bits=8|12|16 (default 8), spacing=sx,sy,sz (default 1,1,1)\n";
  return out;
}

}  // namespace vpsim

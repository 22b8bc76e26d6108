// Spec dispatch, the shared checks and the one conversion rule. The format
// readers (volume_nifti.cpp, volume_nrrd.cpp, volume_raw.cpp) and the
// built-in signals (builtin.cpp) only produce samples; everything about
// limits, windows and rounding lives here so every source behaves the same.
#include "golden/volumes/volume.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <climits>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/memory_error.h"
#include "golden/input/quote.h"
#include "golden/volumes/volume_readers.h"

namespace vpsim {
namespace detail {

void fail_volume(const std::string& spec, const std::string& problem) {
  // The spec is the user's, the problem may quote a header or a library's
  // message: both bounded and escaped (InputError makes it one line).
  throw InputError(quote_input(spec) + ": " + quote_message(problem));
}

// ---- query strings -------------------------------------------------------

Query parse_query(const std::string& spec, std::string_view text) {
  Query query;
  while (!text.empty()) {
    size_t amp = text.find('&');
    std::string_view item = text.substr(0, amp);
    text = amp == std::string_view::npos ? std::string_view{} : text.substr(amp + 1);
    if (item.empty()) continue;
    size_t eq = item.find('=');
    if (eq == std::string_view::npos || eq == 0)
      fail_volume(spec, "query item '" + std::string(item) + "' is not key=value");
    std::string key(item.substr(0, eq));
    for (const auto& [k, v] : query)
      if (k == key) fail_volume(spec, "query key '" + key + "' given twice");
    query.emplace_back(key, std::string(item.substr(eq + 1)));
  }
  return query;
}

int64_t parse_int(const std::string& spec, const std::string& key, const std::string& value) {
  int64_t out = 0;
  auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), out);
  if (ec != std::errc{} || end != value.data() + value.size())
    fail_volume(spec, key + "=" + value + " is not an integer");
  return out;
}

double parse_double(const std::string& spec, const std::string& key, const std::string& value) {
  double out = 0.0;
  auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), out);
  if (ec != std::errc{} || end != value.data() + value.size() || !std::isfinite(out))
    fail_volume(spec, key + "=" + value + " is not a finite number");
  return out;
}

// Splits "a<sep>b<sep>c" into exactly n parts; nullopt if the count differs.
static std::optional<std::vector<std::string>> split_n(std::string_view text, char sep, size_t n) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    size_t pos = text.find(sep, start);
    parts.emplace_back(text.substr(start, pos - start));
    if (pos == std::string_view::npos) break;
    start = pos + 1;
  }
  if (parts.size() != n) return std::nullopt;
  return parts;
}

std::optional<std::array<int64_t, 3>> try_parse_dims(std::string_view value) {
  auto parts = split_n(value, 'x', 3);
  if (!parts) return std::nullopt;
  std::array<int64_t, 3> dims{};
  for (int i = 0; i < 3; ++i) {
    const std::string& p = (*parts)[i];
    auto [end, ec] = std::from_chars(p.data(), p.data() + p.size(), dims[i]);
    if (p.empty() || ec != std::errc{} || end != p.data() + p.size()) return std::nullopt;
  }
  return dims;
}

std::array<int64_t, 3> parse_dims(const std::string& spec, const std::string& value) {
  auto dims = try_parse_dims(value);
  if (!dims) fail_volume(spec, "dims=" + value + " is not WxHxD (three integers)");
  return *dims;
}

std::array<double, 3> parse_spacing(const std::string& spec, const std::string& value) {
  auto parts = split_n(value, ',', 3);
  if (!parts) fail_volume(spec, "spacing=" + value + " is not sx,sy,sz");
  std::array<double, 3> s{};
  for (int i = 0; i < 3; ++i) s[i] = parse_double(spec, "spacing", (*parts)[i]);
  check_spacing(spec, s);
  return s;
}

std::array<double, 2> parse_window(const std::string& spec, const std::string& value) {
  auto parts = split_n(value, ',', 2);
  if (!parts) fail_volume(spec, "window=" + value + " is not lo,hi");
  std::array<double, 2> w{parse_double(spec, "window", (*parts)[0]),
                          parse_double(spec, "window", (*parts)[1])};
  check_window(spec, w);
  return w;
}

int parse_bits(const std::string& spec, const std::string& value) {
  int64_t bits = parse_int(spec, "bits", value);
  if (bits != 8 && bits != 12 && bits != 16) fail_volume(spec, "bits=" + value + " is not 8, 12 or 16");
  return int(bits);
}

void check_option_bits(const std::string& spec, int bits) {
  if (bits == 0 || bits == 8 || bits == 12 || bits == 16) return;
  fail_volume(spec, "bits=" + std::to_string(bits) + " is not 8, 12 or 16 (or 0 for auto)");
}

void check_window(const std::string& spec, const std::array<double, 2>& w) {
  if (std::isfinite(w[0]) && std::isfinite(w[1]) && w[0] < w[1]) return;
  std::ostringstream s;
  s << "window " << w[0] << "," << w[1] << " needs finite lo < hi";
  fail_volume(spec, s.str());
}

// Spacings are limited to [1e-6, 1e6] mm (1 nm .. 1 km): beyond, the float
// gradient arithmetic (1/spacing) and the warp lose their range.
static bool spacing_ok(double v) { return std::isfinite(v) && v >= kMinSpacingMm && v <= kMaxSpacingMm; }
static const char* const kSpacingRange = "must be positive and finite, in [1e-06, 1e+06] mm";

void check_spacing(const std::string& spec, const std::array<double, 3>& sp) {
  for (double v : sp)
    if (!spacing_ok(v)) {
      std::ostringstream s;
      s << "spacing " << sp[0] << "," << sp[1] << "," << sp[2] << " " << kSpacingRange;
      fail_volume(spec, s.str());
    }
}

// ---- sizes and limits ----------------------------------------------------

std::optional<uint64_t> checked_mul(uint64_t a, uint64_t b) {
  uint64_t out = 0;
  if (__builtin_mul_overflow(a, b, &out)) return std::nullopt;
  return out;
}

static std::string dims_text(const std::array<int64_t, 3>& d) {
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

std::array<int, 3> check_dims(const std::string& spec, const std::array<int64_t, 3>& dims,
                              uint64_t max_bytes, unsigned stored_bytes) {
  for (int64_t d : dims) {
    if (d <= 0) fail_volume(spec, "zero or negative dims " + dims_text(dims));
    if (d > INT_MAX) fail_volume(spec, "dims " + dims_text(dims) + " exceed 2147483647 along an axis");
  }
  // One voxel thick is an image, not a volume: interpolation needs two.
  for (int64_t d : dims)
    if (d < 2) fail_volume(spec, "dims " + dims_text(dims) + " are not 3D (need at least 2 voxels per axis)");
  std::optional<uint64_t> count = checked_mul(uint64_t(dims[0]), uint64_t(dims[1]));
  if (count) count = checked_mul(*count, uint64_t(dims[2]));
  std::optional<uint64_t> bytes = count ? checked_mul(*count, 2 + uint64_t(stored_bytes)) : std::nullopt;
  if (!bytes || *bytes > max_bytes) {
    std::string need = bytes ? std::to_string(*bytes) : std::string("more than 2^64");
    const std::string what = stored_bytes ? " bytes to load (2-byte voxels and the file's " +
                                                std::to_string(stored_bytes) + "-byte samples)"
                                          : " bytes of voxels";
    fail_volume(spec, "dims " + dims_text(dims) + " need " + need + what + ", over the limit of " +
                          std::to_string(max_bytes) + " bytes (max_bytes); raise volume.max_mib for a larger volume");
  }
  return {int(dims[0]), int(dims[1]), int(dims[2])};
}

// ---- sample types ----------------------------------------------------------

namespace {
struct TypeInfo {
  SampleType type;
  const char* name;
  size_t size;
};
constexpr TypeInfo kTypes[] = {
    {SampleType::u8, "uint8", 1},   {SampleType::i8, "int8", 1},     {SampleType::u16, "uint16", 2},
    {SampleType::i16, "int16", 2},  {SampleType::u32, "uint32", 4},  {SampleType::i32, "int32", 4},
    {SampleType::f32, "float32", 4}, {SampleType::f64, "float64", 8},
};
}  // namespace

const char* type_name(SampleType type) { return kTypes[int(type)].name; }
size_t type_size(SampleType type) { return kTypes[int(type)].size; }

std::optional<SampleType> type_from_name(std::string_view name) {
  for (const TypeInfo& t : kTypes)
    if (name == t.name) return t.type;
  return std::nullopt;
}

// ---- the conversion --------------------------------------------------------

namespace {

// Calls f with the samples as a typed pointer.
template <typename F>
void visit_samples(const Samples& s, F&& f) {
  switch (s.type) {
    case SampleType::u8: return f(static_cast<const uint8_t*>(s.data));
    case SampleType::i8: return f(static_cast<const int8_t*>(s.data));
    case SampleType::u16: return f(static_cast<const uint16_t*>(s.data));
    case SampleType::i16: return f(static_cast<const int16_t*>(s.data));
    case SampleType::u32: return f(static_cast<const uint32_t*>(s.data));
    case SampleType::i32: return f(static_cast<const int32_t*>(s.data));
    case SampleType::f32: return f(static_cast<const float*>(s.data));
    case SampleType::f64: return f(static_cast<const double*>(s.data));
  }
  VPSIM_CHECK(false);
}

// The source value of one sample: the same expression in both passes.
template <typename T>
double source_value(T raw, const Samples& s) {
  return s.scaled() ? double(raw) * s.slope + s.inter : double(raw);
}

struct Stats {
  double min = std::numeric_limits<double>::infinity();
  double max = -std::numeric_limits<double>::infinity();
  size_t nonfinite = 0;
  size_t first_nonfinite = 0;
};

Stats scan(const Samples& s, size_t n) {
  Stats st;
  visit_samples(s, [&](const auto* p) {
    for (size_t i = 0; i < n; ++i) {
      double v = source_value(p[i], s);
      if (!std::isfinite(v)) {
        if (st.nonfinite++ == 0) st.first_nonfinite = i;
        continue;
      }
      st.min = std::min(st.min, v);
      st.max = std::max(st.max, v);
    }
  });
  return st;
}

int auto_bits(SampleType t) {
  if (t == SampleType::u8 || t == SampleType::i8) return 8;
  if (t == SampleType::u16) return 16;
  return 12;
}

// Unsigned integers whose whole range fits the voxel bits pass unchanged.
bool is_identity(const Samples& s, int bits) {
  if (s.scaled()) return false;
  return s.type == SampleType::u8 || (s.type == SampleType::u16 && bits == 16);
}

std::array<double, 2> auto_window(const Samples& s, const Stats& st, int bits) {
  if (is_identity(s, bits)) return {0.0, double((1u << bits) - 1u)};
  double hi = st.max;
  if (hi == st.min) {
    hi = st.min + 1.0;
    // Past 2^53 adding 1 is lost; any larger value keeps lo < hi.
    if (hi == st.min) hi = std::nextafter(st.min, std::numeric_limits<double>::infinity());
  }
  return {st.min, hi};
}

std::array<double, 3> resolve_spacing(const std::string& spec, const FileSpacing& file,
                                      const VolumeLoadOptions& options) {
  if (options.spacing) return *options.spacing;
  std::array<double, 3> out{1.0, 1.0, 1.0};
  for (int i = 0; i < 3; ++i) {
    if (!file[i]) continue;
    double v = *file[i];
    if (!spacing_ok(v)) {
      std::ostringstream s;
      s << "spacing along " << "xyz"[i] << " in the file is " << v << " (" << kSpacingRange
        << "; override with spacing=sx,sy,sz)";
      fail_volume(spec, s.str());
    }
    out[i] = v;
  }
  return out;
}

}  // namespace

Volume make_volume(const std::string& spec, const std::array<int, 3>& dims, const Samples& samples,
                   const FileSpacing& file_spacing, const VolumeLoadOptions& options) {
  Volume vol;
  vol.dims = dims;
  const size_t n = vol.voxel_count();
  Stats st = scan(samples, n);
  if (st.nonfinite > 0) {
    size_t i = st.first_nonfinite, nx = size_t(dims[0]), ny = size_t(dims[1]);
    std::ostringstream s;
    s << st.nonfinite << " non-finite value(s) (NaN or Inf) in " << type_name(samples.type)
      << " data, first at voxel " << i << " (x=" << i % nx << ", y=" << (i / nx) % ny
      << ", z=" << i / (nx * ny) << ")";
    fail_volume(spec, s.str());
  }
  vol.spacing = resolve_spacing(spec, file_spacing, options);
  vol.bits = options.bits != 0 ? options.bits : auto_bits(samples.type);
  vol.window = options.window ? *options.window : auto_window(samples, st, vol.bits);
  vol.source = spec;
  vol.source_type = type_name(samples.type);
  vol.source_range = {st.min, st.max};

  const double lo = vol.window[0], hi = vol.window[1];
  const uint32_t max_value = vol.max_value();
  allocating("the " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                 " voxel array",
             uint64_t(n) * 2, [&] { vol.voxels.resize(n); });
  visit_samples(samples, [&](const auto* p) {
    for (size_t i = 0; i < n; ++i) vol.voxels[i] = convert_to_voxel(source_value(p[i], samples), lo, hi, max_value);
  });
  return vol;
}

}  // namespace detail

uint16_t convert_to_voxel(double x, double lo, double hi, uint32_t max_value) {
  VPSIM_CHECK_LT(lo, hi);
  VPSIM_CHECK_LE(max_value, 65535u);
  double t = (x - lo) / (hi - lo);
  if (!(t > 0.0)) return 0;  // also catches NaN
  if (t >= 1.0) return uint16_t(max_value);
  return uint16_t(std::round(t * double(max_value)));  // std::round: halves away from zero
}

// ---- dispatch --------------------------------------------------------------

namespace {

using detail::fail_volume;

enum class Format { nifti, nrrd, raw, unknown };

Format format_of(const std::string& path) {
  std::string lower = std::filesystem::path(path).filename().string();
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower.ends_with(".nii") || lower.ends_with(".nii.gz")) return Format::nifti;
  if (lower.ends_with(".nrrd") || lower.ends_with(".nhdr")) return Format::nrrd;
  if (lower.ends_with(".raw")) return Format::raw;
  return Format::unknown;
}

bool is_raw_key(const std::string& key) {
  return key == "dims" || key == "type" || key == "endian" || key == "offset";
}

void apply_raw_key(const std::string& spec, RawLayout& raw, const std::string& key, const std::string& value) {
  if (key == "dims") {
    auto d = detail::parse_dims(spec, value);
    for (int i = 0; i < 3; ++i) {
      if (d[i] > INT_MAX || d[i] < INT_MIN) fail_volume(spec, "dims=" + value + " exceed 2147483647 along an axis");
      raw.dims[i] = int(d[i]);  // zero or negative is reported by check_dims
    }
  } else if (key == "type") {
    if (!detail::type_from_name(value))
      fail_volume(spec, "type=" + value + " is not one of uint8 int8 uint16 int16 uint32 int32 float32 float64");
    raw.type = value;
  } else if (key == "endian") {
    if (value != "little" && value != "big") fail_volume(spec, "endian=" + value + " is not little or big");
    raw.big_endian = value == "big";
  } else {
    int64_t off = detail::parse_int(spec, "offset", value);
    if (off < 0) fail_volume(spec, "offset=" + value + " is negative");
    raw.header_bytes = uint64_t(off);
  }
}

// Query keys override the caller's options.
VolumeLoadOptions apply_query(const std::string& spec, const std::string& path, const detail::Query& query,
                              VolumeLoadOptions options) {
  bool has_raw_key = false;
  for (const auto& [key, value] : query) has_raw_key |= is_raw_key(key);
  if (has_raw_key && !options.raw)
    options.raw = detail::raw_layout_from_name(path).value_or(RawLayout{});
  for (const auto& [key, value] : query) {
    if (is_raw_key(key)) apply_raw_key(spec, *options.raw, key, value);
    else if (key == "spacing") options.spacing = detail::parse_spacing(spec, value);
    else if (key == "bits") options.bits = detail::parse_bits(spec, value);
    else if (key == "window") options.window = detail::parse_window(spec, value);
    else fail_volume(spec, "unknown query key '" + key + "' (valid: dims type endian offset spacing bits window)");
  }
  return options;
}

void check_options(const std::string& spec, const VolumeLoadOptions& options) {
  detail::check_option_bits(spec, options.bits);
  if (options.window) detail::check_window(spec, *options.window);
  if (options.spacing) detail::check_spacing(spec, *options.spacing);
}

// Missing, special and unreadable files get one clear message before any
// library sees the path (input_file.h). A valid volume file is at most
// float64 samples (4 bytes per voxel byte) after a header and extensions of
// up to the budget (NIfTI's vox_offset limit): 5 budgets and 1 MiB.
void check_readable(const std::string& spec, const std::string& path, uint64_t max_bytes) {
  const uint64_t limit = detail::checked_mul(max_bytes, 5).value_or(UINT64_MAX);
  check_input_file(path, spec, limit > UINT64_MAX - (1u << 20) ? UINT64_MAX : limit + (1u << 20), "volume files");
}

}  // namespace

Volume load_volume(const std::string& spec, const VolumeLoadOptions& options) {
  if (is_builtin_spec(spec)) return make_builtin(spec, options);

  size_t q = spec.find('?');
  std::string path = spec.substr(0, q);
  if (path.empty()) fail_volume(spec, "no file path given");
  detail::Query query = q == std::string::npos ? detail::Query{} : detail::parse_query(spec, spec.substr(q + 1));
  VolumeLoadOptions opts = apply_query(spec, path, query, options);
  check_options(spec, opts);
  check_readable(spec, path, opts.max_bytes);

  Format format = format_of(path);
  if (format == Format::nifti || format == Format::nrrd) {
    if (opts.raw) fail_volume(spec, "raw layout (dims, type, endian, offset) applies only to headerless raw files");
    return format == Format::nifti ? detail::read_nifti(spec, path, opts) : detail::read_nrrd(spec, path, opts);
  }
  if (!opts.raw) opts.raw = detail::raw_layout_from_name(path);
  if (!opts.raw) {
    if (format == Format::raw)
      fail_volume(spec, "headerless raw file needs its layout: name it name_WxHxD_type.raw or add ?dims=WxHxD&type=T");
    fail_volume(spec, "unknown volume format (expected .nii, .nii.gz, .nrrd, .nhdr or .raw; "
                      "for other headerless files add ?dims=WxHxD&type=T)");
  }
  return detail::read_raw(spec, path, opts);
}

}  // namespace vpsim

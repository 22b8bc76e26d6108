// The scene loader: TOML text + overrides -> a validated Scene, and back.
//
// Reading goes through `Table`, a view of one TOML table that records every
// key it is asked for (pbrt style); a key nobody asked for is unknown. The
// problems found are collected, not thrown at once, so that an unknown key
// (often the cause of other complaints) is the one reported; otherwise the
// first problem in reading order. docs/scene.md lists every key.
#include "scene.h"

#include <toml++/toml.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <list>
#include <set>
#include <sstream>
#include <string_view>
#include <utility>

#include "errors.h"
#include "golden/input_file.h"
#include "golden/quote.h"
#include "toml_text.h"

namespace vpsim {

// ------------------------------------------------------------ the defaults
// (with the struct initialisers in scene.h, the whole default scene)

std::vector<TfPoint> default_tf_points() {
  // Transparent below 0.45, rising to an opaque ivory at the ρ = 0.5
  // isosurface of the Marschner–Lobb signal and staying so inside it: a solid
  // object, robust to the signal's steep rings (a thin shell would alias).
  return {{0.00, 0.0, 0.00, 0.0, 0.0},
          {0.45, 1.0, 0.85, 0.6, 0.0},
          {0.50, 1.0, 0.85, 0.6, 0.9},
          {1.00, 1.0, 0.85, 0.6, 0.9}};
}

std::vector<Light> default_lights() { return {Light{}}; }  // white headlight, view +z

unsigned crop_preset_mask(CropPreset preset) {
  switch (preset) {
    case CropPreset::None: return 0x7ffffff;
    case CropPreset::SubVolume: return 0x0002000;
    case CropPreset::Cross: return 0x0417410;
    case CropPreset::InvertedCross: return 0x7be8bef;
    case CropPreset::Fence: return 0x2ebfeba;
    case CropPreset::InvertedFence: return 0x5140145;
  }
  VPSIM_CHECK(false);
}

// ------------------------------------------------------------ enum names

namespace {

template <class E>
struct EnumNames;
#define VPSIM_NAMES(E, ...) \
  template <>               \
  struct EnumNames<E> {     \
    static constexpr std::pair<E, const char*> list[] = {__VA_ARGS__}; \
  };
VPSIM_NAMES(ClassifyOrder, {ClassifyOrder::Post, "post"}, {ClassifyOrder::Pre, "pre"},
            {ClassifyOrder::Preintegrated, "preintegrated"})
VPSIM_NAMES(CompositeMode, {CompositeMode::FrontToBack, "front-to-back"},
            {CompositeMode::BackToFront, "back-to-front"}, {CompositeMode::Mip, "mip"},
            {CompositeMode::MinIp, "minip"}, {CompositeMode::Lmip, "lmip"})
VPSIM_NAMES(Interpolation, {Interpolation::Trilinear, "trilinear"},
            {Interpolation::Nearest, "nearest"})
VPSIM_NAMES(GradientEstimator, {GradientEstimator::SampleGrid, "sample-grid"},
            {GradientEstimator::VoxelInterpolated, "voxel-interpolated"})
VPSIM_NAMES(GmMode, {GmMode::Off, "off"}, {GmMode::Step, "step"}, {GmMode::Table, "table"})
VPSIM_NAMES(CropPreset, {CropPreset::None, "none"}, {CropPreset::SubVolume, "subvolume"},
            {CropPreset::Cross, "cross"}, {CropPreset::InvertedCross, "inverted-cross"},
            {CropPreset::Fence, "fence"}, {CropPreset::InvertedFence, "inverted-fence"})
VPSIM_NAMES(ClipKeep, {ClipKeep::Inside, "inside"}, {ClipKeep::Outside, "outside"})
#undef VPSIM_NAMES

template <class E>
const char* name_of(E v) {
  for (const auto& [e, name] : EnumNames<E>::list)
    if (e == v) return name;
  VPSIM_CHECK(false);
}

}  // namespace

const char* to_string(ClassifyOrder v) { return name_of(v); }
const char* to_string(CompositeMode v) { return name_of(v); }
const char* to_string(Interpolation v) { return name_of(v); }
const char* to_string(GradientEstimator v) { return name_of(v); }
const char* to_string(GmMode v) { return name_of(v); }
const char* to_string(CropPreset v) { return name_of(v); }
const char* to_string(ClipKeep v) { return name_of(v); }

namespace {

// ------------------------------------------------------------ text

// The shortest text that reads back as exactly `v` ("0.3", "1e-07", "nan").
std::string number_text(double v) {
  char buf[40];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string toml_float(double v) {
  std::string s = number_text(v);
  if (s.find_first_of(".eni") == std::string::npos) s += ".0";  // "30" -> "30.0"
  return s;
}

std::string toml_string(const std::string& s) {
  std::ostringstream os;
  os << toml::toml_formatter{toml::value<std::string>{s}, toml::format_flags::allow_unicode_strings};
  return os.str();
}

template <size_t N>
std::string list_text(const std::array<double, N>& a, std::string (*fmt)(double) = number_text) {
  std::string s = "[";
  for (size_t i = 0; i < N; ++i) s += (i ? ", " : "") + fmt(a[i]);
  return s + "]";
}

// One line of TOML-like text for a node, for messages.
std::string node_text(const toml::node& n) {
  if (auto* s = n.as_string()) return toml_string(s->get());
  if (auto* f = n.as_floating_point()) return number_text(f->get());
  if (auto* a = n.as_array()) {
    std::string s = "[";
    for (size_t i = 0; i < a->size(); ++i) s += (i ? ", " : "") + node_text(*a->get(i));
    return s + "]";
  }
  if (auto* t = n.as_table()) {
    std::string s = "{";
    for (auto&& [k, v] : *t) s += (s.size() > 1 ? ", " : " ") + std::string(k.str()) + " = " + node_text(v);
    return s + " }";
  }
  std::ostringstream os;  // integers, booleans, dates and times
  n.visit([&](auto&& v) { os << v; });
  return os.str();
}

// "string \"abc\"", "float 2.5", "array [1, 2]": what was found instead.
std::string describe(const toml::node& n) {
  static constexpr const char* kind[] = {"nothing", "table",   "array", "string",   "integer",
                                         "float",   "boolean", "date",  "time", "date-time"};
  return std::string(kind[static_cast<int>(n.type())]) + " " + quote_input(node_text(n), 40);
}

size_t edit_distance(std::string_view a, std::string_view b) {  // with transpositions
  std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
  for (size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (size_t i = 1; i <= a.size(); ++i)
    for (size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] != b[j - 1])});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::pair<std::string_view, std::string_view> split_last(std::string_view path) {
  size_t dot = path.rfind('.');
  if (dot == std::string_view::npos) return {"", path};
  return {path.substr(0, dot), path.substr(dot + 1)};
}

// The known key most like `unknown`: a near spelling, or the same name in another table.
std::string closest_key(const std::string& unknown, const std::vector<std::string>& known) {
  auto [parent, leaf] = split_last(unknown);
  size_t best = std::max<size_t>(1, leaf.size() / 3) + 1;
  std::string found;
  for (const auto& k : known) {
    auto [kparent, kleaf] = split_last(k);
    size_t d = std::min(edit_distance(unknown, k), edit_distance(leaf, kleaf) + (parent != kparent));
    if (d < best) {
      best = d;
      found = k;
    }
  }
  return found;
}

// ------------------------------------------------------------ reading

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxShadingCoefficient = 1000;

// An allowed interval of numbers.
struct Bound {
  double lo = -kInf, hi = kInf;
  bool lo_open = false;
  bool ok(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
  std::string text() const {
    if (hi == kInf) return (lo_open ? "> " : ">= ") + number_text(lo);
    return "in [" + number_text(lo) + ", " + number_text(hi) + "]";
  }
};
constexpr Bound kAny{};
Bound in(double lo, double hi) { return {lo, hi, false}; }
Bound above(double lo) { return {lo, kInf, true}; }
Bound at_least(double lo) { return {lo, kInf, false}; }

std::optional<double> as_number(const toml::node& n) {  // integers are numbers too
  if (auto* f = n.as_floating_point()) return f->get();
  if (auto* i = n.as_integer()) return double(i->get());
  return std::nullopt;
}

class Table;

// What one parse knows: where the text came from, every key looked for, and the problems.
struct Context {
  std::string origin;
  std::vector<std::pair<std::string, std::string>> overrides;  // dotted path, override text
  std::vector<std::string> known;                              // every key looked for
  struct Record {
    const toml::table* table;
    std::string path;
    std::set<std::string, std::less<>> used;
  };
  std::list<Record> records;  // every table read (stable addresses)
  std::optional<std::string> first_error;

  Table open(const toml::table* t, std::string path);

  std::string where(const std::string& key) const {
    std::string s = quote_input(origin);
    for (auto it = overrides.rbegin(); it != overrides.rend(); ++it)
      if (key == it->first || key.starts_with(it->first + ".")) {
        s += " (" + override_label(it->second) + ")";
        break;
      }
    return s + ": " + quote_input(key) + ": ";
  }
  void error(const std::string& key, const std::string& msg) {
    if (!first_error) first_error = where(key) + msg;
  }

  // Throws the first unknown key, else the first other problem.
  void throw_if_any() const {
    for (const auto& r : records) {
      if (!r.table) continue;
      for (auto&& [k, v] : *r.table) {
        if (r.used.count(k.str())) continue;
        std::string key = r.path.empty() ? std::string(k.str()) : r.path + "." + std::string(k.str());
        std::string msg = where(key) + "unknown key";
        // A long key is no typo (and the edit distance is quadratic in it).
        std::string near = key.size() <= 128 ? closest_key(key, known) : std::string();
        if (!near.empty()) msg += "; did you mean " + near + "?";
        fail_input(msg);
      }
    }
    if (first_error) fail_input(*first_error);
  }
};

// One TOML table (possibly absent: then every key takes its default).
class Table {
 public:
  Table(Context& cx, Context::Record& rec) : cx_(&cx), rec_(&rec) {}

  std::string key(std::string_view k) const {
    return rec_->path.empty() ? std::string(k) : rec_->path + "." + std::string(k);
  }
  bool has(std::string_view k) const { return rec_->table && rec_->table->contains(k); }
  void error(std::string_view k, const std::string& msg) { cx_->error(key(k), msg); }
  void require(bool ok, std::string_view k, const std::string& what, const std::string& got) {
    if (!ok) error(k, "must be " + what + ", got " + got);
  }

  // A finite number within `b`; none when absent (or wrong).
  std::optional<double> number(std::string_view k, Bound b = kAny) {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    auto v = as_number(*n);
    if (!v || !std::isfinite(*v)) {
      error(k, std::string(v ? "expected a finite number" : "expected a number") + ", got " + describe(*n));
      return std::nullopt;
    }
    require(b.ok(*v), k, b.text(), number_text(*v));
    return v;
  }
  double number(std::string_view k, double def, Bound b = kAny) { return number(k, b).value_or(def); }

  int64_t integer(std::string_view k, int64_t def, int64_t lo, int64_t hi) {
    const toml::node* n = find(k);
    if (!n) return def;
    auto* i = n->as_integer();
    if (!i) {
      error(k, "expected an integer, got " + describe(*n));
      return def;
    }
    require(i->get() >= lo && i->get() <= hi, k,
            "an integer in " + std::to_string(lo) + ".." + std::to_string(hi), std::to_string(i->get()));
    return i->get();
  }

  int64_t integer_of(std::string_view k, int64_t def, std::initializer_list<int64_t> allowed) {
    int64_t v = integer(k, def, std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::max());
    std::string list;
    for (int64_t a : allowed) list += (list.empty() ? "" : ", ") + std::to_string(a);
    require(std::find(allowed.begin(), allowed.end(), v) != allowed.end(), k, "one of " + list,
            std::to_string(v));
    return v;
  }

  bool boolean(std::string_view k, bool def) {
    const toml::node* n = find(k);
    if (!n) return def;
    if (auto* b = n->as_boolean()) return b->get();
    error(k, "expected a boolean (true or false), got " + describe(*n));
    return def;
  }

  std::string string(std::string_view k, std::string def) {
    const toml::node* n = find(k);
    if (!n) return def;
    auto* s = n->as_string();
    if (!s) {
      error(k, "expected a string, got " + describe(*n));
      return def;
    }
    require(!s->get().empty(), k, "a non-empty string", "\"\"");
    return s->get();
  }

  template <class E>
  E choice(std::string_view k, E def) {
    const toml::node* n = find(k);
    if (!n) return def;
    std::string names;
    for (const auto& [e, name] : EnumNames<E>::list) {
      if (n->as_string() && n->as_string()->get() == name) return e;
      names += (names.empty() ? "\"" : ", \"") + std::string(name) + "\"";
    }
    error(k, "expected one of " + names + ", got " + describe(*n));
    return def;
  }

  // An array of N numbers, each within `b`; none when absent (or wrong).
  template <size_t N>
  std::optional<std::array<double, N>> numbers(std::string_view k, Bound b = kAny) {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    auto v = numbers_of<N>(*n);
    if (!v) {
      error(k, expected_numbers(N) + ", got " + describe(*n));
      return std::nullopt;
    }
    require(std::all_of(v->begin(), v->end(), [&](double x) { return b.ok(x); }), k,
            std::to_string(N) + " numbers each " + b.text(), list_text(*v));
    return v;
  }
  template <size_t N>
  std::array<double, N> numbers(std::string_view k, const std::array<double, N>& def, Bound b = kAny) {
    return numbers<N>(k, b).value_or(def);
  }

  // An array of arrays of N numbers; none when absent; `layout` names the N.
  template <size_t N>
  std::optional<std::vector<std::array<double, N>>> rows(std::string_view k, const char* layout) {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    std::vector<std::array<double, N>> out;
    auto* a = n->as_array();
    if (!a) {
      error(k, "expected an array of " + std::string(layout) + " arrays, got " + describe(*n));
      return out;
    }
    for (size_t i = 0; i < a->size(); ++i) {
      auto v = numbers_of<N>(*a->get(i));
      if (!v) cx_->error(key(k) + "." + std::to_string(i),
                         expected_numbers(N) + " " + layout + ", got " + describe(*a->get(i)));
      else out.push_back(*v);
    }
    return out;
  }

  Table table(std::string_view k) {
    const toml::node* n = find(k);
    const toml::table* t = n ? n->as_table() : nullptr;
    if (n && !t) error(k, "expected a table, got " + describe(*n));
    return cx_->open(t, key(k));
  }

  // An array of tables ([[name]]); none when absent.
  std::optional<std::vector<Table>> tables(std::string_view k) {
    const toml::node* n = find(k);
    if (!n) return std::nullopt;
    std::vector<Table> out;
    auto* a = n->as_array();
    if (!a) {
      error(k, "expected an array of tables, got " + describe(*n));
      return out;
    }
    for (size_t i = 0; i < a->size(); ++i) {
      std::string ki = key(k) + "." + std::to_string(i);
      if (auto* t = a->get(i)->as_table()) out.push_back(cx_->open(t, ki));
      else cx_->error(ki, "expected a table, got " + describe(*a->get(i)));
    }
    return out;
  }

 private:
  const toml::node* find(std::string_view k) {
    rec_->used.emplace(k);
    cx_->known.push_back(key(k));
    return rec_->table ? rec_->table->get(k) : nullptr;
  }
  static std::string expected_numbers(size_t n) {
    return "expected an array of " + std::to_string(n) + " finite numbers";
  }
  template <size_t N>
  static std::optional<std::array<double, N>> numbers_of(const toml::node& n) {
    auto* a = n.as_array();
    if (!a || a->size() != N) return std::nullopt;
    std::array<double, N> v{};
    for (size_t i = 0; i < N; ++i) {
      auto x = as_number(*a->get(i));
      if (!x || !std::isfinite(*x)) return std::nullopt;
      v[i] = *x;
    }
    return v;
  }

  Context* cx_;
  Context::Record* rec_;
};

Table Context::open(const toml::table* t, std::string path) {
  records.push_back({t, std::move(path), {}});
  return Table(*this, records.back());
}

bool is_zero(const Vec3d& v) { return v[0] == 0 && v[1] == 0 && v[2] == 0; }
double length(const Vec3d& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }
// v / max|v_i| (for non-zero v): its squares neither underflow nor overflow.
Vec3d rescaled(const Vec3d& v) {
  const double m = std::max({std::abs(v[0]), std::abs(v[1]), std::abs(v[2])});
  return {v[0] / m, v[1] / m, v[2] / m};
}
bool parallel(const Vec3d& a0, const Vec3d& b0) {  // for non-zero a0, b0 of any magnitude
  const Vec3d a = rescaled(a0), b = rescaled(b0);
  Vec3d c{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  return length(c) <= 1e-9 * length(a) * length(b);
}
std::string pair_text(const std::array<double, 2>& a) { return list_text(a); }

// [lo, hi] with lo < hi, or lo <= hi when `allow_equal`; none when absent.
std::optional<std::array<double, 2>> interval(Table& t, std::string_view k, bool allow_equal) {
  auto v = t.numbers<2>(k);
  if (v)
    t.require(allow_equal ? (*v)[0] <= (*v)[1] : (*v)[0] < (*v)[1], k,
              allow_equal ? "[lo, hi] with lo <= hi" : "[lo, hi] with lo < hi", pair_text(*v));
  return v;
}

void read_volume(Table t, Scene::VolumeSection& v) {
  v.source = t.string("source", v.source);
  v.bits = int(t.integer_of("bits", v.bits, {0, 8, 12, 16}));
  v.window = interval(t, "window", false);
  v.spacing = t.numbers<3>("spacing", above(0));
  v.max_mib = t.number("max_mib", v.max_mib, above(0));
}

void read_view(Table t, Scene::ViewSection& v) {
  v.azimuth = t.number("azimuth", v.azimuth);
  v.elevation = t.number("elevation", v.elevation);
  v.roll = t.number("roll", v.roll);
  v.direction = t.numbers<3>("direction");
  if (v.direction) t.require(!is_zero(*v.direction), "direction", "non-zero", list_text(*v.direction));
  v.up = t.numbers<3>("up", v.up);
  t.require(!is_zero(v.up), "up", "non-zero", list_text(v.up));
  if (v.direction && !is_zero(*v.direction) && !is_zero(v.up))
    if (parallel(v.up, *v.direction))
      t.error("up", "must not be parallel to view.direction " + list_text(*v.direction) + ", got " +
                        list_text(v.up));
  v.width = int(t.integer("width", v.width, 1, 16384));
  v.height = int(t.integer("height", v.height, 1, 16384));
  v.zoom = t.number("zoom", v.zoom, above(0));
  v.background = t.numbers<3>("background", v.background, in(0, 1));
}

void read_gradient_modulation(Table t, Scene::ClassificationSection::GradientModulation& g) {
  g.mode = t.choice("mode", g.mode);
  g.threshold = t.number("threshold", g.threshold, at_least(0));
  if (auto rows = t.rows<2>("points", "[|gradient|, factor]")) {
    g.points = *rows;
    t.require(g.points.size() >= 2, "points", "at least 2 [|gradient|, factor] pairs",
              std::to_string(g.points.size()));
    for (size_t i = 0; i < g.points.size(); ++i) {
      std::string k = "points." + std::to_string(i);
      const auto& p = g.points[i];
      t.require(p[0] >= 0 && p[1] >= 0 && p[1] <= 1, k, "[|gradient| >= 0, factor in [0, 1]]",
                pair_text(p));
      if (i > 0 && !(p[0] > g.points[i - 1][0]))
        t.error(k, "|gradient| must be > the previous pair's " + number_text(g.points[i - 1][0]) +
                       " (strictly increasing), got " + pair_text(p));
    }
  } else if (g.mode == GmMode::Table) {
    t.error("points", "required when classification.gradient_modulation.mode = \"table\"");
  }
  g.opacity = t.boolean("opacity", g.opacity);
  g.diffuse = t.boolean("diffuse", g.diffuse);
  g.specular = t.boolean("specular", g.specular);
}

void read_classification(Table t, Scene::ClassificationSection& c) {
  c.order = t.choice("order", c.order);
  auto rows = t.rows<5>("points", "[value, r, g, b, a]");
  c.table_file = t.string("table_file", c.table_file);
  if (rows && t.has("table_file")) {
    t.error("points", "not allowed together with classification.table_file (" +
                          toml_string(c.table_file) + "); give one or the other");
  } else if (rows) {
    t.require(rows->size() >= 2, "points", "at least 2 points", std::to_string(rows->size()));
    for (size_t i = 0; i < rows->size(); ++i) {
      const auto& p = (*rows)[i];
      std::string k = "points." + std::to_string(i);
      t.require(std::all_of(p.begin(), p.end(), [](double x) { return x >= 0 && x <= 1; }), k,
                "[value, r, g, b, a] each in [0, 1]", list_text(p));
      if (i > 0 && !(p[0] > (*rows)[i - 1][0]))
        t.error(k, "value must be > the previous point's " + number_text((*rows)[i - 1][0]) +
                       " (strictly increasing), got " + list_text(p));
      c.points.push_back({p[0], p[1], p[2], p[3], p[4]});
    }
  } else if (c.table_file.empty()) {
    c.points = default_tf_points();
  }
  c.table_size = int(t.integer("table_size", c.table_size, 256, 4096));
  c.opacity_correction = t.boolean("opacity_correction", c.opacity_correction);
  c.reference_spacing = t.number("reference_spacing", c.reference_spacing, at_least(0));
  c.preintegration_size = int(t.integer("preintegration_size", c.preintegration_size, 16, 1024));
  read_gradient_modulation(t.table("gradient_modulation"), c.gradient_modulation);
}

void read_shading(Table t, Scene::ShadingSection& s) {
  s.enabled = t.boolean("enabled", s.enabled);
  s.ambient = t.number("ambient", s.ambient, at_least(0));
  s.diffuse = t.number("diffuse", s.diffuse, at_least(0));
  s.specular = t.number("specular", s.specular, at_least(0));
  // Bounded so that a shaded sample, at most ambient + 8 diffuse + 8 specular
  // (8 lights of colour <= 1), stays finite in float through compositing.
  for (auto [key, value] : {std::pair{"ambient", s.ambient}, {"diffuse", s.diffuse}, {"specular", s.specular}})
    if (value > kMaxShadingCoefficient)
      t.error(key, "must be <= " + number_text(kMaxShadingCoefficient) + ", got " + number_text(value));
  s.exponent = t.number("exponent", s.exponent, in(1, 128));
  auto lights = t.tables("lights");
  if (!lights) {
    s.lights = default_lights();
    return;
  }
  t.require(lights->size() <= 8, "lights", "at most 8 lights", std::to_string(lights->size()));
  for (Table& lt : *lights) {
    Light l;
    l.direction = lt.numbers<3>("direction", l.direction);
    lt.require(!is_zero(l.direction), "direction", "non-zero", list_text(l.direction));
    l.color = lt.numbers<3>("color", l.color, in(0, 1));
    s.lights.push_back(l);
  }
}

void read_compositing(Table t, Scene::CompositingSection& c) {
  c.mode = t.choice("mode", c.mode);
  c.lmip_threshold = t.number("lmip_threshold", c.lmip_threshold, in(0, 1));
  c.early_termination = t.number("early_termination", c.early_termination, in(0, 1));
}

void read_sampling(Table t, Scene::SamplingSection& s) {
  s.supersampling = int(t.integer_of("supersampling", s.supersampling, {1, 2, 4, 8}));
  s.interpolation = t.choice("interpolation", s.interpolation);
  s.gradient = t.choice("gradient", s.gradient);
  if (s.interpolation == Interpolation::Nearest && s.supersampling != 1)
    t.error("interpolation", "\"nearest\" requires sampling.supersampling = 1, got " +
                                 std::to_string(s.supersampling));
}

void read_crop(Table t, Scene::CropSection& c) {
  c.enabled = t.boolean("enabled", c.enabled);
  c.preset = t.choice("preset", c.preset);
  c.mask = unsigned(t.integer("mask", c.mask, 0, 0x7ffffff));
  if (c.preset != CropPreset::None) {
    unsigned preset_mask = crop_preset_mask(c.preset);
    if (t.has("mask") && c.mask != preset_mask) {
      std::ostringstream os;
      os << std::hex << "absent (or 0x" << preset_mask << ") with crop.preset = \""
         << to_string(c.preset) << "\", got 0x" << c.mask;
      t.error("mask", "must be " + os.str());
    }
    c.mask = preset_mask;
  }
  c.x = interval(t, "x", true).value_or(c.x);
  c.y = interval(t, "y", true).value_or(c.y);
  c.z = interval(t, "z", true).value_or(c.z);
}

void read_clip(Table t, ClipPlane& p) {
  p.normal = t.numbers<3>("normal", p.normal);
  t.require(!is_zero(p.normal), "normal", "non-zero", list_text(p.normal));
  double len = length(p.normal);
  if (!is_zero(p.normal) && !(len >= 1e-150 && len <= 1e150)) {  // tiny or huge: sqrt(n·n) under/overflows
    p.normal = rescaled(p.normal);
    len = length(p.normal);
  }
  if (len > 0 && std::abs(len - 1) > 1e-12)  // keeps a re-read of a unit normal exact
    for (double& x : p.normal) x /= len;
  p.distance = t.number("distance", p.distance);
  p.thickness = t.number("thickness", above(0));
  p.falloff = t.number("falloff", p.falloff, at_least(0));
  p.keep = t.choice("keep", p.keep);
}

Scene read_scene(Context& cx, const toml::table& root) {
  Scene s;
  Table top = cx.open(&root, "");
  read_volume(top.table("volume"), s.volume);
  read_view(top.table("view"), s.view);
  read_classification(top.table("classification"), s.classification);
  read_shading(top.table("shading"), s.shading);
  read_compositing(top.table("compositing"), s.compositing);
  read_sampling(top.table("sampling"), s.sampling);
  read_crop(top.table("crop"), s.crop);
  if (auto clips = top.tables("clip")) {
    top.require(clips->size() <= 4, "clip", "at most 4 planes", std::to_string(clips->size()));
    for (Table& ct : *clips) read_clip(ct, s.clip.emplace_back());
  }
  if (s.classification.order == ClassifyOrder::Preintegrated &&
      s.compositing.mode != CompositeMode::FrontToBack)
    cx.error("classification.order", std::string("\"preintegrated\" requires compositing.mode = ") +
                                         "\"front-to-back\", got \"" + to_string(s.compositing.mode) + "\"");
  return s;
}

// ------------------------------------------------------------ overrides

std::string trim(std::string_view s) {
  size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
  return b == std::string_view::npos ? std::string() : std::string(s.substr(b, e - b + 1));
}

std::optional<size_t> as_index(const std::string& part) {
  auto digit = [](char ch) { return ch >= '0' && ch <= '9'; };
  if (part.empty() || part.size() > 9 || !std::all_of(part.begin(), part.end(), digit))
    return std::nullopt;
  return std::stoul(part);
}

// Puts `value` at the dotted `path` of `root`, replacing what is there; tables
// (or arrays, before an index) are created as needed; an index may address an
// array element or append exactly one.
void insert_at(toml::table& root, const std::vector<std::string>& path, const toml::node& value,
               const std::string& text) {
  auto bad = [&](const std::string& what) { fail_input(override_label(text) + ": " + what); };
  toml::node* cur = &root;
  std::string at;
  for (size_t i = 0; i < path.size(); ++i) {
    const std::string& part = path[i];
    bool last = i + 1 == path.size();
    bool next_index = !last && as_index(path[i + 1]);
    if (auto* t = cur->as_table()) {
      if (!last && t->contains(part)) cur = t->get(part);
      else if (last) t->insert_or_assign(part, value);
      else if (next_index) cur = &t->insert_or_assign(part, toml::array{}).first->second;
      else cur = &t->insert_or_assign(part, toml::table{}).first->second;
    } else if (auto* a = cur->as_array()) {
      auto idx = as_index(part);
      if (!idx) bad(quote_input(at) + " is an array; \"" + quote_input(part) + "\" is not an index");
      if (*idx > a->size())
        bad("index " + part + " skips past the end of " + quote_input(at) + " (" + std::to_string(a->size()) +
            " elements)");
      if (*idx == a->size()) {
        if (last) a->push_back(value);
        else if (next_index) a->push_back(toml::array{});
        else a->push_back(toml::table{});
      } else if (last) {
        a->replace(a->cbegin() + std::ptrdiff_t(*idx), value);
      }
      cur = a->get(*idx);
    } else {
      bad(quote_input(at) + " is " + describe(*cur) + ", not a table");
    }
    at += (at.empty() ? "" : ".") + part;
  }
}

// Applies "dotted.key=value" overrides; records which paths they set.
void apply_overrides(toml::table& root, const std::vector<std::string>& overrides, Context& cx) {
  for (const std::string& text : overrides) {
    size_t eq = text.find('=');
    if (eq == std::string::npos) fail_input(override_label(text) + ": expected dotted.key=value");
    std::string key = trim(std::string_view(text).substr(0, eq));
    std::string raw = trim(std::string_view(text).substr(eq + 1));
    std::vector<std::string> path;
    for (size_t b = 0;;) {
      size_t dot = key.find('.', b);
      path.push_back(trim(std::string_view(key).substr(b, dot == std::string::npos ? dot : dot - b)));
      if (path.back().empty()) fail_input(override_label(text) + ": empty key or key component");
      if (dot == std::string::npos) break;
      b = dot + 1;
    }
    // The value as TOML if it is one, else the raw text as a string.
    toml::table parsed;
    const std::string doc = "x = " + raw;
    try {
      parsed = toml::parse(toml_safe_text(doc));
    } catch (const toml::parse_error&) {
    } catch (const TomlTextError&) {
    }
    if (parsed.size() != 1 || !parsed.contains("x")) {
      // A number TOML cannot hold is an error, not the string "1e309".
      if (const std::string why = number_out_of_range(raw); !why.empty())
        fail_input(override_label(text) + ": " + why);
      // A TOML string is UTF-8: anything else could not be written back (scene_to_toml).
      if (!valid_utf8(raw)) fail_input(override_label(text) + ": the value is not valid UTF-8");
      parsed = toml::table{{"x", raw}};
    }
    insert_at(root, path, *parsed.get("x"), text);
    std::string dotted;
    for (const auto& p : path) dotted += (dotted.empty() ? "" : ".") + p;
    cx.overrides.emplace_back(dotted, text);
  }
}

toml::table parse_toml(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(toml_safe_text(text), std::string_view(origin));
  } catch (const TomlTextError& e) {
    fail_input(quote_input(origin) + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) + ": " + e.what);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    fail_input(quote_input(origin) + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) + ": " +
               quote_message(e.description()));
  }
}

}  // namespace

// ------------------------------------------------------------ public

Scene parse_scene(const std::string& toml_text, const std::string& origin,
                  const std::vector<std::string>& overrides) {
  toml::table root = parse_toml(toml_text, origin);
  Context cx;
  cx.origin = origin;
  apply_overrides(root, overrides, cx);
  Scene s = read_scene(cx, root);
  cx.throw_if_any();
  return s;
}

Scene load_scene_file(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_scene(read_input_file(path, path, kMaxTextFileBytes, "scene files"), path, overrides);
}

Scene default_scene(const std::vector<std::string>& overrides) {
  return parse_scene("", "<default>", overrides);
}

std::string scene_to_toml(const Scene& s) {
  std::ostringstream os;
  auto kv = [&](const char* k, const std::string& v) { os << k << " = " << v << '\n'; };
  auto num = [&](const char* k, double v) { kv(k, toml_float(v)); };
  auto integer = [&](const char* k, int64_t v) { kv(k, std::to_string(v)); };
  auto boolean = [&](const char* k, bool v) { kv(k, v ? "true" : "false"); };
  auto str = [&](const char* k, const std::string& v) { kv(k, toml_string(v)); };
  auto name = [&](const char* k, auto e) { kv(k, toml_string(to_string(e))); };
  auto list = [&](const char* k, const auto& a) { kv(k, list_text(a, toml_float)); };

  os << "# vpsim scene, resolved: every key with the value used (docs/scene.md)\n";
  const auto& v = s.volume;
  os << "\n[volume]\n";
  str("source", v.source);
  integer("bits", v.bits);
  if (v.window) list("window", *v.window);
  else os << "# window: absent = the source's value range\n";
  if (v.spacing) list("spacing", *v.spacing);
  else os << "# spacing: absent = the file's spacing\n";
  num("max_mib", v.max_mib);

  const auto& w = s.view;
  os << "\n[view]\n";
  num("azimuth", w.azimuth);
  num("elevation", w.elevation);
  num("roll", w.roll);
  if (w.direction) list("direction", *w.direction);
  else os << "# direction: absent = from azimuth and elevation\n";
  list("up", w.up);
  integer("width", w.width);
  integer("height", w.height);
  num("zoom", w.zoom);
  list("background", w.background);

  const auto& c = s.classification;
  os << "\n[classification]\n";
  name("order", c.order);
  if (!c.table_file.empty()) {
    str("table_file", c.table_file);
  } else {
    os << "points = [\n";
    for (const TfPoint& p : c.points)
      os << "  " << list_text(std::array<double, 5>{p.value, p.r, p.g, p.b, p.a}, toml_float) << ",\n";
    os << "]\n";
  }
  integer("table_size", c.table_size);
  boolean("opacity_correction", c.opacity_correction);
  num("reference_spacing", c.reference_spacing);
  integer("preintegration_size", c.preintegration_size);
  const auto& g = c.gradient_modulation;
  os << "\n[classification.gradient_modulation]\n";
  name("mode", g.mode);
  num("threshold", g.threshold);
  if (!g.points.empty()) {
    os << "points = [";
    for (size_t i = 0; i < g.points.size(); ++i) os << (i ? ", " : "") << list_text(g.points[i], toml_float);
    os << "]\n";
  }
  boolean("opacity", g.opacity);
  boolean("diffuse", g.diffuse);
  boolean("specular", g.specular);

  const auto& h = s.shading;
  os << "\n[shading]\n";
  boolean("enabled", h.enabled);
  num("ambient", h.ambient);
  num("diffuse", h.diffuse);
  num("specular", h.specular);
  num("exponent", h.exponent);
  if (h.lights.empty()) kv("lights", "[]");
  for (const Light& l : h.lights) {
    os << "\n[[shading.lights]]\n";
    list("direction", l.direction);
    list("color", l.color);
  }

  os << "\n[compositing]\n";
  name("mode", s.compositing.mode);
  num("lmip_threshold", s.compositing.lmip_threshold);
  num("early_termination", s.compositing.early_termination);

  os << "\n[sampling]\n";
  integer("supersampling", s.sampling.supersampling);
  name("interpolation", s.sampling.interpolation);
  name("gradient", s.sampling.gradient);

  const auto& r = s.crop;
  os << "\n[crop]\n";
  boolean("enabled", r.enabled);
  name("preset", r.preset);
  std::ostringstream mask;
  mask << "0x" << std::hex << (r.preset == CropPreset::None ? r.mask : crop_preset_mask(r.preset));
  kv("mask", mask.str());
  list("x", r.x);
  list("y", r.y);
  list("z", r.z);

  for (const ClipPlane& p : s.clip) {
    os << "\n[[clip]]\n";
    list("normal", p.normal);
    num("distance", p.distance);
    if (p.thickness) num("thickness", *p.thickness);
    num("falloff", p.falloff);
    name("keep", p.keep);
  }
  return os.str();
}

}  // namespace vpsim

// The scene loader: TOML text + overrides -> a validated Scene, and back.
//
// Reading goes through golden/input/toml_reader.h's key table, which records every
// key it is asked for (pbrt style); a key nobody asked for is unknown.
// docs/scene.md lists every key.
#include "golden/scene/scene.h"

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

#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/quote.h"
#include "golden/input/toml_keys.h"
#include "golden/input/toml_reader.h"
#include "golden/input/toml_text.h"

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

// ------------------------------------------------------------ the key list
// (golden/input/toml_keys.h): each table's keys once, read and written from it

constexpr double kMaxShadingCoefficient = 1000;

using Table = TomlTable;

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

template <class E>
constexpr const auto& names = EnumNames<E>::list;

// Checks of one key's value (golden/input/toml_keys.h's Check).
struct NonZero {
  void operator()(Table& t, std::string_view k, const Vec3d& v) const {
    t.require(!is_zero(v), k, "non-zero", list_text(v));
  }
};
// [lo, hi] with lo < hi, or lo <= hi when `allow_equal`.
struct Interval {
  bool allow_equal;
  void operator()(Table& t, std::string_view k, const std::array<double, 2>& v) const {
    t.require(allow_equal ? v[0] <= v[1] : v[0] < v[1], k,
              allow_equal ? "[lo, hi] with lo <= hi" : "[lo, hi] with lo < hi", pair_text(v));
  }
};

}  // namespace

template <>
struct KeyList<Scene::VolumeSection> {
  template <class Io, class V>
  static void keys(Io& io, V& v) {
    io.string("source", v.source);
    io.integer_of("bits", v.bits, {0, 8, 12, 16});
    io.maybe_numbers("window", v.window, kAny, "the source's value range", Interval{false});
    io.maybe_numbers("spacing", v.spacing, above(0), "the file's spacing");
    io.number("max_mib", v.max_mib, above(0));
  }
};

template <>
struct KeyList<Scene::ViewSection> {
  template <class Io, class V>
  static void keys(Io& io, V& v) {
    io.number("azimuth", v.azimuth);
    io.number("elevation", v.elevation);
    io.number("roll", v.roll);
    io.maybe_numbers("direction", v.direction, kAny, "from azimuth and elevation", NonZero{});
    io.numbers("up", v.up, kAny, NonZero{});
    if constexpr (Io::reading)
      if (v.direction && !is_zero(*v.direction) && !is_zero(v.up) && parallel(v.up, *v.direction))
        io.table().error("up", "must not be parallel to view.direction " + list_text(*v.direction) +
                                   ", got " + list_text(v.up));
    io.integer("width", v.width, 1, 16384);
    io.integer("height", v.height, 1, 16384);
    io.number("zoom", v.zoom, above(0));
    io.numbers("background", v.background, in(0, 1));
  }
};

namespace {

void read_gradient_points(Table& t, Scene::ClassificationSection::GradientModulation& g) {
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
}

// On one line: [[0.0, 0.0], [0.5, 1.0]]; none when there are none.
void write_gradient_points(KeyWriter& w, const std::vector<std::array<double, 2>>& points) {
  if (points.empty()) return;
  std::string text = "[";
  for (size_t i = 0; i < points.size(); ++i) text += (i ? ", " : "") + list_text(points[i], toml_float);
  w.line("points", text + "]");
}

// `points` or `table_file`, one or the other; neither is the default points.
void read_points_or_file(Table& t, Scene::ClassificationSection& c) {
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
}

// One point a line.
void write_points_or_file(KeyWriter& w, const Scene::ClassificationSection& c) {
  if (!c.table_file.empty()) return w.string("table_file", c.table_file);
  std::string text = "[\n";
  for (const TfPoint& p : c.points)
    text += "  " + list_text(std::array<double, 5>{p.value, p.r, p.g, p.b, p.a}, toml_float) + ",\n";
  w.line("points", text + "]");
}

}  // namespace

template <>
struct KeyList<Scene::ClassificationSection::GradientModulation> {
  template <class Io, class V>
  static void keys(Io& io, V& g) {
    io.choice("mode", g.mode, names<GmMode>);
    io.number("threshold", g.threshold, at_least(0));
    if constexpr (Io::reading) read_gradient_points(io.table(), g);
    else write_gradient_points(io, g.points);
    io.boolean("opacity", g.opacity);
    io.boolean("diffuse", g.diffuse);
    io.boolean("specular", g.specular);
  }
};

template <>
struct KeyList<Scene::ClassificationSection> {
  template <class Io, class V>
  static void keys(Io& io, V& c) {
    io.choice("order", c.order, names<ClassifyOrder>);
    if constexpr (Io::reading) read_points_or_file(io.table(), c);
    else write_points_or_file(io, c);
    io.integer("table_size", c.table_size, 256, 4096);
    io.boolean("opacity_correction", c.opacity_correction);
    io.number("reference_spacing", c.reference_spacing, at_least(0));
    io.integer("preintegration_size", c.preintegration_size, 16, 1024);
    io.table("gradient_modulation", c.gradient_modulation);
  }
};

template <>
struct KeyList<Light> {
  template <class Io, class V>
  static void keys(Io& io, V& l) {
    io.numbers("direction", l.direction, kAny, NonZero{});
    io.numbers("color", l.color, in(0, 1));
  }
};

template <>
struct KeyList<Scene::ShadingSection> {
  template <class Io, class V>
  static void keys(Io& io, V& s) {
    io.boolean("enabled", s.enabled);
    io.number("ambient", s.ambient, at_least(0));
    io.number("diffuse", s.diffuse, at_least(0));
    io.number("specular", s.specular, at_least(0));
    // Bounded so that a shaded sample, at most ambient + 8 diffuse + 8 specular
    // (8 lights of colour <= 1), stays finite in float through compositing.
    if constexpr (Io::reading)
      for (auto [key, value] : {std::pair{"ambient", s.ambient}, {"diffuse", s.diffuse}, {"specular", s.specular}})
        if (value > kMaxShadingCoefficient)
          io.table().error(key, "must be <= " + number_text(kMaxShadingCoefficient) + ", got " + number_text(value));
    io.number("exponent", s.exponent, in(1, 128));
    io.tables("lights", s.lights, 8, "at most 8 lights", default_lights);
  }
};

template <>
struct KeyList<Scene::CompositingSection> {
  template <class Io, class V>
  static void keys(Io& io, V& c) {
    io.choice("mode", c.mode, names<CompositeMode>);
    io.number("lmip_threshold", c.lmip_threshold, in(0, 1));
    io.number("early_termination", c.early_termination, in(0, 1));
  }
};

template <>
struct KeyList<Scene::SamplingSection> {
  template <class Io, class V>
  static void keys(Io& io, V& s) {
    io.integer_of("supersampling", s.supersampling, {1, 2, 4, 8});
    io.choice("interpolation", s.interpolation, names<Interpolation>);
    io.choice("gradient", s.gradient, names<GradientEstimator>);
    if constexpr (Io::reading)
      if (s.interpolation == Interpolation::Nearest && s.supersampling != 1)
        io.table().error("interpolation", "\"nearest\" requires sampling.supersampling = 1, got " +
                                              std::to_string(s.supersampling));
  }
};

namespace {

// A preset sets the mask: a mask given with it must be the preset's.
void read_mask(Table& t, Scene::CropSection& c) {
  c.mask = unsigned(t.integer("mask", c.mask, 0, 0x7ffffff));
  if (c.preset == CropPreset::None) return;
  unsigned preset_mask = crop_preset_mask(c.preset);
  if (t.has("mask") && c.mask != preset_mask) {
    std::ostringstream os;
    os << std::hex << "absent (or 0x" << preset_mask << ") with crop.preset = \"" << to_string(c.preset)
       << "\", got 0x" << c.mask;
    t.error("mask", "must be " + os.str());
  }
  c.mask = preset_mask;
}

// In hex: 0x7ffffff.
void write_mask(KeyWriter& w, const Scene::CropSection& c) {
  std::ostringstream mask;
  mask << "0x" << std::hex << (c.preset == CropPreset::None ? c.mask : crop_preset_mask(c.preset));
  w.line("mask", mask.str());
}

// A unit normal (a non-zero one; zero is an error already).
void normalise(Vec3d& n) {
  double len = length(n);
  if (!is_zero(n) && !(len >= 1e-150 && len <= 1e150)) {  // tiny or huge: sqrt(n·n) under/overflows
    n = rescaled(n);
    len = length(n);
  }
  if (len > 0 && std::abs(len - 1) > 1e-12)  // keeps a re-read of a unit normal exact
    for (double& x : n) x /= len;
}

}  // namespace

template <>
struct KeyList<Scene::CropSection> {
  template <class Io, class V>
  static void keys(Io& io, V& c) {
    io.boolean("enabled", c.enabled);
    io.choice("preset", c.preset, names<CropPreset>);
    if constexpr (Io::reading) read_mask(io.table(), c);
    else write_mask(io, c);
    io.numbers("x", c.x, kAny, Interval{true});
    io.numbers("y", c.y, kAny, Interval{true});
    io.numbers("z", c.z, kAny, Interval{true});
  }
};

template <>
struct KeyList<ClipPlane> {
  template <class Io, class V>
  static void keys(Io& io, V& p) {
    io.numbers("normal", p.normal, kAny, NonZero{});
    if constexpr (Io::reading) normalise(p.normal);
    io.number("distance", p.distance);
    io.maybe_number("thickness", p.thickness, above(0), nullptr);
    io.number("falloff", p.falloff, at_least(0));
    io.choice("keep", p.keep, names<ClipKeep>);
  }
};

template <>
struct KeyList<Scene> {
  template <class Io, class V>
  static void keys(Io& io, V& s) {
    io.table("volume", s.volume);
    io.table("view", s.view);
    io.table("classification", s.classification);
    io.table("shading", s.shading);
    io.table("compositing", s.compositing);
    io.table("sampling", s.sampling);
    io.table("crop", s.crop);
    io.tables("clip", s.clip, 4, "at most 4 planes", nullptr);
    if constexpr (Io::reading)
      if (s.classification.order == ClassifyOrder::Preintegrated &&
          s.compositing.mode != CompositeMode::FrontToBack)
        io.table().error("classification.order", std::string("\"preintegrated\" requires compositing.mode = ") +
                                                     "\"front-to-back\", got \"" + to_string(s.compositing.mode) +
                                                     "\"");
  }
};

namespace {

Scene read_scene(TomlReader& cx, const toml::table& root) {
  Scene s;
  KeyReader top(cx.open(&root, ""));
  KeyList<Scene>::keys(top, s);
  return s;
}

// ------------------------------------------------------------ overrides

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
void apply_overrides(toml::table& root, const std::vector<std::string>& overrides, TomlReader& cx) {
  for (const std::string& text : overrides) {
    TomlOverride o;
    try {
      o = parse_override(text);
    } catch (const TomlOverrideError& e) {
      fail_input(e.what());
    }
    insert_at(root, o.path, o.value(), text);
    cx.overridden(o.dotted, text);
  }
}

toml::table parse_toml(const std::string& text, const std::string& origin) {
  try {
    return parse_toml_text(text, origin);
  } catch (const TomlSyntaxError& e) {
    fail_input(quote_input(origin) + ":" + std::to_string(e.line) + ":" + std::to_string(e.column) + ": " + e.what);
  }
}

}  // namespace

// ------------------------------------------------------------ public

Scene parse_scene(const std::string& toml_text, const std::string& origin,
                  const std::vector<std::string>& overrides) {
  toml::table root = parse_toml(toml_text, origin);
  TomlReader cx(origin);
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
  os << "# vpsim scene, resolved: every key with the value used (docs/scene.md)\n";
  KeyWriter top(os, "");
  KeyList<Scene>::keys(top, s);
  return os.str();
}

std::vector<std::string> scene_keys_asked(const std::string& toml_text) {
  toml::table root = parse_toml(toml_text, "<keys>");
  TomlReader cx("<keys>");
  read_scene(cx, root);
  return cx.known();
}

}  // namespace vpsim

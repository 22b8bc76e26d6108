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

// ------------------------------------------------------------ text

std::string toml_float(double v) {
  std::string s = number_text(v);
  if (s.find_first_of(".eni") == std::string::npos) s += ".0";  // "30" -> "30.0"
  return s;
}

// ------------------------------------------------------------ reading

constexpr double kMaxShadingCoefficient = 1000;

using Table = TomlTable;

template <class E>
E choice(Table& t, std::string_view k, E def) {
  return t.choice(k, def, EnumNames<E>::list);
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
  g.mode = choice(t, "mode", g.mode);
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
  c.order = choice(t, "order", c.order);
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
  c.mode = choice(t, "mode", c.mode);
  c.lmip_threshold = t.number("lmip_threshold", c.lmip_threshold, in(0, 1));
  c.early_termination = t.number("early_termination", c.early_termination, in(0, 1));
}

void read_sampling(Table t, Scene::SamplingSection& s) {
  s.supersampling = int(t.integer_of("supersampling", s.supersampling, {1, 2, 4, 8}));
  s.interpolation = choice(t, "interpolation", s.interpolation);
  s.gradient = choice(t, "gradient", s.gradient);
  if (s.interpolation == Interpolation::Nearest && s.supersampling != 1)
    t.error("interpolation", "\"nearest\" requires sampling.supersampling = 1, got " +
                                 std::to_string(s.supersampling));
}

void read_crop(Table t, Scene::CropSection& c) {
  c.enabled = t.boolean("enabled", c.enabled);
  c.preset = choice(t, "preset", c.preset);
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
  p.keep = choice(t, "keep", p.keep);
}

Scene read_scene(TomlReader& cx, const toml::table& root) {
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

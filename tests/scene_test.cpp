// The scene loader: defaults, every key, validation, overrides, round trip.
#include "golden/scene/scene.h"

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include <unistd.h>

#include "golden/input/errors.h"

namespace vpsim {
namespace {

const std::string kDocs = std::string(VPSIM_TESTS_DIR) + "/../docs";

Scene parse(const std::string& text, const std::vector<std::string>& overrides = {}) {
  return parse_scene(text, "scene.toml", overrides);
}

// The InputError message of parsing `text`, or "" if it parsed.
std::string error_of(const std::string& text, const std::vector<std::string>& overrides = {}) {
  try {
    parse(text, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// Parsing fails with one line naming the origin and containing every `part`.
void expect_error(const std::string& text, const std::vector<std::string>& parts,
                  const std::vector<std::string>& overrides = {}) {
  std::string msg = error_of(text, overrides);
  SCOPED_TRACE("scene: " + text + "\nmessage: " + msg);
  ASSERT_FALSE(msg.empty()) << "parsed without error";
  EXPECT_EQ(msg.rfind("scene.toml", 0), 0u);
  EXPECT_EQ(msg.find('\n'), std::string::npos);
  for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << "missing: " << p;
}

// ------------------------------------------------------------ defaults

TEST(SceneDefaults, AreTheStructInitialisersPlusLoaderDefaults) {
  Scene expected;
  expected.classification.points = default_tf_points();
  expected.shading.lights = default_lights();
  EXPECT_EQ(default_scene(), expected);
  EXPECT_EQ(parse(""), expected);
  EXPECT_EQ(parse("[view]\n[shading]\n"), expected);
}

TEST(SceneDefaults, TransferFunctionAndLight) {
  auto pts = default_tf_points();
  ASSERT_GE(pts.size(), 2u);
  EXPECT_EQ(pts.front().value, 0);
  EXPECT_EQ(pts.back().value, 1);
  for (size_t i = 1; i < pts.size(); ++i) EXPECT_GT(pts[i].value, pts[i - 1].value);
  // Opaque enough at the Marschner–Lobb isosurface 0.5, transparent well below.
  double a_at_half = 0;
  for (const auto& p : pts)
    if (p.value == 0.5) a_at_half = p.a;
  EXPECT_GE(a_at_half, 0.8);
  EXPECT_EQ(pts.front().a, 0);
  auto lights = default_lights();
  ASSERT_EQ(lights.size(), 1u);
  EXPECT_EQ(lights[0].direction, (Vec3d{0, 0, 1}));
  EXPECT_EQ(lights[0].color, (Vec3d{1, 1, 1}));
}

TEST(SceneDefaults, DefaultSceneFileMatches) {
  Scene s = load_scene_file(kDocs + "/scenes/default.toml");
  EXPECT_EQ(s, default_scene());
}

// ------------------------------------------------------------ every key

const char* kFull = R"(
[volume]
source = "/data/head.nii.gz"
bits = 12
window = [10, 200.5]
spacing = [0.5, 0.75, 1.25]
max_mib = 512

[view]
azimuth = -45.5
elevation = 10
roll = 5
direction = [1, -1, 0.5]
up = [0, 0, 1]
width = 640
height = 480
zoom = 1.5
background = [0.1, 0.2, 0.3]

[classification]
order = "pre"
points = [[0, 0, 0, 0, 0], [0.3, 1, 0.5, 0.25, 0.125], [1, 1, 1, 1, 1]]
table_size = 256
opacity_correction = false
reference_spacing = 0.5
preintegration_size = 64

[classification.gradient_modulation]
mode = "table"
threshold = 0.25
points = [[0, 0], [0.5, 0.75], [2, 1]]
opacity = false
diffuse = true
specular = true

[shading]
enabled = false
ambient = 0.1
diffuse = 0.6
specular = 0.5
exponent = 40

[[shading.lights]]
direction = [1, 1, 1]
color = [1, 0.9, 0.8]

[[shading.lights]]
direction = [-1, 0, 0]

[compositing]
mode = "lmip"
lmip_threshold = 0.4
early_termination = 0.95

[sampling]
supersampling = 4
interpolation = "trilinear"
gradient = "voxel-interpolated"

[crop]
enabled = true
preset = "none"
mask = 0x0002000
x = [10, 20]
y = [5.5, 30]
z = [0, 0]

[[clip]]
normal = [0, 0, 2]
distance = -3.5
thickness = 4
falloff = 1.5
keep = "outside"

[[clip]]
normal = [1, 0, 0]
)";

TEST(SceneParse, EveryKey) {
  Scene s = parse(kFull);
  EXPECT_EQ(s.volume.source, "/data/head.nii.gz");
  EXPECT_EQ(s.volume.bits, 12);
  EXPECT_EQ(s.volume.window, (std::array<double, 2>{10, 200.5}));
  EXPECT_EQ(s.volume.spacing, (Vec3d{0.5, 0.75, 1.25}));
  EXPECT_EQ(s.volume.max_mib, 512);

  EXPECT_EQ(s.view.azimuth, -45.5);
  EXPECT_EQ(s.view.elevation, 10);
  EXPECT_EQ(s.view.roll, 5);
  EXPECT_EQ(s.view.direction, (Vec3d{1, -1, 0.5}));
  EXPECT_EQ(s.view.up, (Vec3d{0, 0, 1}));
  EXPECT_EQ(s.view.width, 640);
  EXPECT_EQ(s.view.height, 480);
  EXPECT_EQ(s.view.zoom, 1.5);
  EXPECT_EQ(s.view.background, (Vec3d{0.1, 0.2, 0.3}));

  const auto& c = s.classification;
  EXPECT_EQ(c.order, ClassifyOrder::Pre);
  ASSERT_EQ(c.points.size(), 3u);
  EXPECT_EQ(c.points[1], (TfPoint{0.3, 1, 0.5, 0.25, 0.125}));
  EXPECT_EQ(c.table_file, "");
  EXPECT_EQ(c.table_size, 256);
  EXPECT_FALSE(c.opacity_correction);
  EXPECT_EQ(c.reference_spacing, 0.5);
  EXPECT_EQ(c.preintegration_size, 64);
  const auto& g = c.gradient_modulation;
  EXPECT_EQ(g.mode, GmMode::Table);
  EXPECT_EQ(g.threshold, 0.25);
  ASSERT_EQ(g.points.size(), 3u);
  EXPECT_EQ(g.points[1], (std::array<double, 2>{0.5, 0.75}));
  EXPECT_FALSE(g.opacity);
  EXPECT_TRUE(g.diffuse);
  EXPECT_TRUE(g.specular);

  EXPECT_FALSE(s.shading.enabled);
  EXPECT_EQ(s.shading.ambient, 0.1);
  EXPECT_EQ(s.shading.diffuse, 0.6);
  EXPECT_EQ(s.shading.specular, 0.5);
  EXPECT_EQ(s.shading.exponent, 40);
  ASSERT_EQ(s.shading.lights.size(), 2u);
  EXPECT_EQ(s.shading.lights[0].direction, (Vec3d{1, 1, 1}));
  EXPECT_EQ(s.shading.lights[0].color, (Vec3d{1, 0.9, 0.8}));
  EXPECT_EQ(s.shading.lights[1].direction, (Vec3d{-1, 0, 0}));
  EXPECT_EQ(s.shading.lights[1].color, (Vec3d{1, 1, 1}));

  EXPECT_EQ(s.compositing.mode, CompositeMode::Lmip);
  EXPECT_EQ(s.compositing.lmip_threshold, 0.4);
  EXPECT_EQ(s.compositing.early_termination, 0.95);

  EXPECT_EQ(s.sampling.supersampling, 4);
  EXPECT_EQ(s.sampling.interpolation, Interpolation::Trilinear);
  EXPECT_EQ(s.sampling.gradient, GradientEstimator::VoxelInterpolated);

  EXPECT_TRUE(s.crop.enabled);
  EXPECT_EQ(s.crop.preset, CropPreset::None);
  EXPECT_EQ(s.crop.mask, 0x0002000u);
  EXPECT_EQ(s.crop.x, (std::array<double, 2>{10, 20}));
  EXPECT_EQ(s.crop.y, (std::array<double, 2>{5.5, 30}));
  EXPECT_EQ(s.crop.z, (std::array<double, 2>{0, 0}));

  ASSERT_EQ(s.clip.size(), 2u);
  EXPECT_EQ(s.clip[0].normal, (Vec3d{0, 0, 1}));  // normalised
  EXPECT_EQ(s.clip[0].distance, -3.5);
  EXPECT_EQ(s.clip[0].thickness, 4.0);
  EXPECT_EQ(s.clip[0].falloff, 1.5);
  EXPECT_EQ(s.clip[0].keep, ClipKeep::Outside);
  EXPECT_EQ(s.clip[1].normal, (Vec3d{1, 0, 0}));
  EXPECT_FALSE(s.clip[1].thickness.has_value());
  EXPECT_EQ(s.clip[1].keep, ClipKeep::Inside);
}

TEST(SceneParse, EnumNames) {
  struct Case {
    std::string text;
    std::function<bool(const Scene&)> ok;
  };
  std::vector<Case> cases = {
      {"[classification]\norder = \"post\"", [](auto& s) { return s.classification.order == ClassifyOrder::Post; }},
      {"[classification]\norder = \"preintegrated\"",
       [](auto& s) { return s.classification.order == ClassifyOrder::Preintegrated; }},
      {"[compositing]\nmode = \"front-to-back\"", [](auto& s) { return s.compositing.mode == CompositeMode::FrontToBack; }},
      {"[compositing]\nmode = \"back-to-front\"", [](auto& s) { return s.compositing.mode == CompositeMode::BackToFront; }},
      {"[compositing]\nmode = \"mip\"", [](auto& s) { return s.compositing.mode == CompositeMode::Mip; }},
      {"[compositing]\nmode = \"minip\"", [](auto& s) { return s.compositing.mode == CompositeMode::MinIp; }},
      {"[sampling]\ninterpolation = \"nearest\"", [](auto& s) { return s.sampling.interpolation == Interpolation::Nearest; }},
      {"[sampling]\ngradient = \"sample-grid\"", [](auto& s) { return s.sampling.gradient == GradientEstimator::SampleGrid; }},
      {"[classification.gradient_modulation]\nmode = \"step\"",
       [](auto& s) { return s.classification.gradient_modulation.mode == GmMode::Step; }},
      {"[classification.gradient_modulation]\nmode = \"off\"",
       [](auto& s) { return s.classification.gradient_modulation.mode == GmMode::Off; }},
      {"[[clip]]\nkeep = \"inside\"", [](auto& s) { return s.clip.at(0).keep == ClipKeep::Inside; }},
  };
  for (const auto& c : cases) EXPECT_TRUE(c.ok(parse(c.text))) << c.text;
  const std::pair<const char*, CropPreset> presets[] = {
      {"none", CropPreset::None},   {"subvolume", CropPreset::SubVolume},
      {"cross", CropPreset::Cross}, {"inverted-cross", CropPreset::InvertedCross},
      {"fence", CropPreset::Fence}, {"inverted-fence", CropPreset::InvertedFence}};
  for (auto [name, preset] : presets) {
    Scene s = parse(std::string("[crop]\npreset = \"") + name + "\"");
    EXPECT_EQ(s.crop.preset, preset);
    EXPECT_EQ(s.crop.mask, crop_preset_mask(preset)) << name;
    EXPECT_STREQ(to_string(preset), name);
  }
  EXPECT_STREQ(to_string(CompositeMode::Lmip), "lmip");
  EXPECT_STREQ(to_string(GradientEstimator::VoxelInterpolated), "voxel-interpolated");
}

TEST(SceneParse, IntegersAreNumbersButFloatsAreNotIntegers) {
  EXPECT_EQ(parse("[view]\nzoom = 2").view.zoom, 2.0);
  expect_error("[view]\nwidth = 512.0", {"view.width", "expected an integer", "float 512"});
  expect_error("[volume]\nbits = 8.5", {"volume.bits", "float 8.5"});
}

TEST(SceneParse, TypeErrorsNameKeyAndValue) {
  expect_error("[view]\nazimuth = \"abc\"", {"scene.toml: view.azimuth: expected a number, got string \"abc\""});
  expect_error("[shading]\nenabled = 1", {"shading.enabled", "expected a boolean", "integer 1"});
  expect_error("[volume]\nsource = 3", {"volume.source", "expected a string", "integer 3"});
  expect_error("view = 3", {"scene.toml: view: expected a table, got integer 3"});
  expect_error("[view]\nup = [0, 1]", {"view.up", "expected an array of 3", "array [0, 1]"});
  expect_error("[view]\nup = [0, \"a\", 1]", {"view.up", "[0, \"a\", 1]"});
  expect_error("[compositing]\nmode = \"average\"", {"compositing.mode", "\"front-to-back\"", "\"average\""});
  expect_error("[compositing]\nmode = 2", {"compositing.mode", "integer 2"});
  expect_error("[shading]\nlights = 1", {"shading.lights", "expected an array of tables"});
  expect_error("clip = [1, 2]", {"clip.0", "expected a table", "integer 1"});
  expect_error("[classification]\npoints = [[0, 0, 0, 0], [1, 1, 1, 1, 1]]",
               {"classification.points.0", "5 finite numbers", "[0, 0, 0, 0]"});
  expect_error("[classification]\npoints = 1", {"classification.points", "integer 1"});
}

// ------------------------------------------------------------ validation

TEST(SceneValidation, Volume) {
  expect_error("[volume]\nbits = 10", {"volume.bits", "one of 0, 8, 12, 16", "got 10"});
  expect_error("[volume]\nsource = \"\"", {"volume.source", "non-empty"});
  expect_error("[volume]\nwindow = [5, 5]", {"volume.window", "lo < hi", "[5, 5]"});
  expect_error("[volume]\nwindow = [5, 2]", {"volume.window", "[5, 2]"});
  expect_error("[volume]\nwindow = [0, inf]", {"volume.window", "finite", "inf"});
  expect_error("[volume]\nspacing = [1, 0, 1]", {"volume.spacing", "> 0", "[1, 0, 1]"});
  expect_error("[volume]\nspacing = [1, -2, 1]", {"volume.spacing", "[1, -2, 1]"});
  expect_error("[volume]\nmax_mib = 0", {"volume.max_mib", "> 0", "got 0"});
  for (int bits : {0, 8, 12, 16}) EXPECT_EQ(parse("[volume]\nbits = " + std::to_string(bits)).volume.bits, bits);
}

TEST(SceneValidation, View) {
  expect_error("[view]\nwidth = 0", {"view.width", "1..16384", "got 0"});
  expect_error("[view]\nheight = 16385", {"view.height", "got 16385"});
  expect_error("[view]\nwidth = 99999999999", {"view.width", "99999999999"});
  EXPECT_EQ(parse("[view]\nwidth = 16384\nheight = 1").view.width, 16384);
  expect_error("[view]\nzoom = 0", {"view.zoom", "> 0", "got 0"});
  expect_error("[view]\nzoom = -1.5", {"view.zoom", "got -1.5"});
  expect_error("[view]\nbackground = [0, 1.5, 0]", {"view.background", "in [0, 1]", "[0, 1.5, 0]"});
  expect_error("[view]\nbackground = [-0.1, 0, 0]", {"view.background", "-0.1"});
  expect_error("[view]\ndirection = [0, 0, 0]", {"view.direction", "non-zero", "[0, 0, 0]"});
  expect_error("[view]\nup = [0, 0, 0]", {"view.up", "non-zero"});
  expect_error("[view]\ndirection = [0, 2, 0]\nup = [0, -1, 0]", {"view.up", "parallel", "[0, -1, 0]"});
  EXPECT_NO_THROW(parse("[view]\nup = [0, 0, 1]"));  // no direction: up unused by az/el
}

TEST(SceneValidation, Classification) {
  expect_error("[classification]\ntable_size = 255", {"classification.table_size", "256..4096", "255"});
  expect_error("[classification]\ntable_size = 4097", {"classification.table_size", "4097"});
  EXPECT_EQ(parse("[classification]\ntable_size = 1000").classification.table_size, 1000);
  expect_error("[classification]\npoints = [[0, 0, 0, 0, 0]]", {"classification.points", "at least 2", "got 1"});
  expect_error("[classification]\npoints = []", {"classification.points", "at least 2", "got 0"});
  expect_error("[classification]\npoints = [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1.5]]",
               {"classification.points.1", "in [0, 1]", "[1, 1, 1, 1, 1.5]"});
  expect_error("[classification]\npoints = [[-0.5, 0, 0, 0, 0], [1, 1, 1, 1, 1]]",
               {"classification.points.0", "-0.5"});
  expect_error("[classification]\npoints = [[0.5, 0, 0, 0, 0], [0.5, 1, 1, 1, 1]]",
               {"classification.points.1", "strictly increasing", "[0.5, 1, 1, 1, 1]"});
  expect_error("[classification]\npoints = [[0.6, 0, 0, 0, 0], [0.5, 1, 1, 1, 1]]",
               {"classification.points.1", "0.6"});
  expect_error("[classification]\ntable_file = \"t.txt\"\npoints = [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]",
               {"classification.points", "classification.table_file", "t.txt"});
  Scene s = parse("[classification]\ntable_file = \"t.txt\"");
  EXPECT_EQ(s.classification.table_file, "t.txt");
  EXPECT_TRUE(s.classification.points.empty());
  expect_error("[classification]\nreference_spacing = -1", {"classification.reference_spacing", ">= 0", "-1"});
  expect_error("[classification]\npreintegration_size = 8", {"classification.preintegration_size", "16..1024", "8"});
  expect_error("[classification]\npreintegration_size = 2048", {"classification.preintegration_size", "2048"});
  expect_error("[classification]\norder = \"preintegrated\"\n[compositing]\nmode = \"mip\"",
               {"classification.order", "\"preintegrated\" requires compositing.mode = \"front-to-back\"", "\"mip\""});
  EXPECT_NO_THROW(parse("[classification]\norder = \"preintegrated\""));
}

TEST(SceneValidation, GradientModulation) {
  const std::string gm = "[classification.gradient_modulation]\n";
  expect_error(gm + "threshold = -0.1", {"classification.gradient_modulation.threshold", ">= 0", "-0.1"});
  expect_error(gm + "mode = \"table\"", {"classification.gradient_modulation.points", "required", "\"table\""});
  expect_error(gm + "points = [[0, 0]]", {"classification.gradient_modulation.points", "at least 2", "got 1"});
  expect_error(gm + "points = [[0, 0], [1, 1.5]]", {"classification.gradient_modulation.points.1", "[1, 1.5]"});
  expect_error(gm + "points = [[-1, 0], [1, 1]]", {"classification.gradient_modulation.points.0", "[-1, 0]"});
  expect_error(gm + "points = [[1, 0], [1, 1]]",
               {"classification.gradient_modulation.points.1", "previous pair", "strictly increasing", "[1, 1]"});
  expect_error(gm + "points = [[0, 0, 0], [1, 1]]", {"classification.gradient_modulation.points.0", "[0, 0, 0]"});
  EXPECT_EQ(parse(gm + "mode = \"step\"\nthreshold = 0.5").classification.gradient_modulation.threshold, 0.5);
}

TEST(SceneValidation, Shading) {
  expect_error("[shading]\nambient = -0.1", {"shading.ambient", ">= 0", "-0.1"});
  expect_error("[shading]\ndiffuse = -1", {"shading.diffuse", "-1"});
  expect_error("[shading]\nspecular = -1", {"shading.specular", "-1"});
  expect_error("[shading]\nexponent = 0.5", {"shading.exponent", "in [1, 128]", "0.5"});
  expect_error("[shading]\nexponent = 129", {"shading.exponent", "129"});
  expect_error("[[shading.lights]]\ndirection = [0, 0, 0]", {"shading.lights.0.direction", "non-zero"});
  expect_error("[[shading.lights]]\n[[shading.lights]]\ncolor = [2, 0, 0]", {"shading.lights.1.color", "[2, 0, 0]"});
  std::string nine;
  for (int i = 0; i < 9; ++i) nine += "[[shading.lights]]\n";
  expect_error(nine, {"shading.lights", "at most 8", "got 9"});
  EXPECT_EQ(parse(nine.substr(std::string("[[shading.lights]]\n").size())).shading.lights.size(), 8u);
  EXPECT_TRUE(parse("[shading]\nlights = []").shading.lights.empty());  // explicitly none
}

TEST(SceneValidation, CompositingAndSampling) {
  expect_error("[compositing]\nlmip_threshold = 1.5", {"compositing.lmip_threshold", "in [0, 1]", "1.5"});
  expect_error("[compositing]\nearly_termination = -0.5", {"compositing.early_termination", "-0.5"});
  expect_error("[sampling]\nsupersampling = 3", {"sampling.supersampling", "one of 1, 2, 4, 8", "got 3"});
  expect_error("[sampling]\nsupersampling = 16", {"sampling.supersampling", "16"});
  for (int s : {1, 2, 4, 8})
    EXPECT_EQ(parse("[sampling]\nsupersampling = " + std::to_string(s)).sampling.supersampling, s);
  expect_error("[sampling]\ninterpolation = \"nearest\"\nsupersampling = 2",
               {"sampling.interpolation", "requires sampling.supersampling = 1", "got 2"});
  expect_error("[sampling]\ninterpolation = \"cubic\"", {"sampling.interpolation", "\"cubic\""});
}

TEST(SceneValidation, Crop) {
  expect_error("[crop]\nmask = -1", {"crop.mask", "0..134217727", "-1"});
  expect_error("[crop]\nmask = 0x8000000", {"crop.mask", "134217728"});
  EXPECT_EQ(parse("[crop]\nmask = 0x7ffffff").crop.mask, 0x7ffffffu);
  EXPECT_EQ(parse("[crop]\nmask = 0").crop.mask, 0u);
  expect_error("[crop]\npreset = \"cross\"\nmask = 1", {"crop.mask", "crop.preset = \"cross\"", "0x417410", "0x1"});
  EXPECT_EQ(parse("[crop]\npreset = \"fence\"\nmask = 0x2ebfeba").crop.mask, 0x2ebfebau);
  expect_error("[crop]\nx = [5, 4]", {"crop.x", "lo <= hi", "[5, 4]"});
  expect_error("[crop]\ny = [1, 0]", {"crop.y"});
  expect_error("[crop]\nz = [1, nan]", {"crop.z", "nan"});
  EXPECT_EQ(parse("[crop]\nz = [3, 3]").crop.z, (std::array<double, 2>{3, 3}));
  expect_error("[crop]\npreset = \"diagonal\"", {"crop.preset", "\"inverted-fence\"", "\"diagonal\""});
}

TEST(SceneValidation, Clip) {
  std::string five;
  for (int i = 0; i < 5; ++i) five += "[[clip]]\n";
  expect_error(five, {"scene.toml: clip: must be at most 4 planes, got 5"});
  expect_error("[[clip]]\nnormal = [0, 0, 0]", {"clip.0.normal", "non-zero"});
  expect_error("[[clip]]\n[[clip]]\nthickness = 0", {"clip.1.thickness", "> 0", "got 0"});
  expect_error("[[clip]]\nfalloff = -1", {"clip.0.falloff", ">= 0", "-1"});
  expect_error("[[clip]]\nkeep = \"both\"", {"clip.0.keep", "\"both\""});
  Scene s = parse("[[clip]]\nnormal = [3, 4, 0]");
  EXPECT_DOUBLE_EQ(s.clip[0].normal[0], 0.6);
  EXPECT_DOUBLE_EQ(s.clip[0].normal[1], 0.8);
}

TEST(SceneValidation, NanAndInfinityAreRejectedEverywhere) {
  const char* keys[] = {"[view]\nazimuth", "[view]\nelevation", "[view]\nroll",
                        "[view]\nzoom", "[volume]\nmax_mib", "[shading]\nexponent",
                        "[classification]\nreference_spacing", "[compositing]\nlmip_threshold",
                        "[[clip]]\ndistance", "[[clip]]\nthickness", "[classification.gradient_modulation]\nthreshold"};
  for (const char* k : keys)
    for (const char* v : {"nan", "inf", "-inf", "+nan"}) {
      std::string text = std::string(k) + " = " + v;
      std::string key = std::string(k).substr(std::string(k).find('\n') + 1);
      expect_error(text, {key, "finite", v[0] == '+' ? "nan" : v});
    }
  expect_error("[view]\ndirection = [0, nan, 1]", {"view.direction", "finite", "[0, nan, 1]"});
  expect_error("[view]\nbackground = [0, 0, inf]", {"view.background", "inf"});
  expect_error("[classification]\npoints = [[0, 0, 0, 0, 0], [1, 1, 1, nan, 1]]", {"classification.points.1", "nan"});
  expect_error("[[shading.lights]]\ndirection = [-inf, 0, 0]", {"shading.lights.0.direction", "-inf"});
}

// ------------------------------------------------------------ unknown keys

TEST(SceneUnknownKeys, AreErrorsWithSuggestions) {
  expect_error("[view]\nazimut = 3", {"scene.toml: view.azimut: unknown key; did you mean view.azimuth?"});
  expect_error("[view]\nwidht = 3", {"view.widht", "did you mean view.width?"});
  expect_error("[veiw]\nwidth = 3", {"veiw: unknown key", "did you mean view?"});
  expect_error("[view]\nexponent = 3", {"view.exponent", "did you mean shading.exponent?"});
  expect_error("[[shading.lights]]\ncolour = [1, 1, 1]", {"shading.lights.0.colour", "did you mean shading.lights.0.color?"});
  expect_error("[[clip]]\n[[clip]]\nnormall = [1, 0, 0]", {"clip.1.normall", "did you mean clip.1.normal?"});
  expect_error("[classification.gradient_modulaton]", {"classification.gradient_modulaton", "gradient_modulation"});
  std::string msg = error_of("[volume]\nzzzzqqq = 1");
  EXPECT_NE(msg.find("volume.zzzzqqq: unknown key"), std::string::npos);
  EXPECT_EQ(msg.find("did you mean"), std::string::npos) << msg;
}

TEST(SceneUnknownKeys, AreReportedBeforeOtherProblems) {
  // The misspelt key explains the "required" complaint; it is the one reported.
  expect_error("[classification.gradient_modulation]\nmode = \"table\"\npoint = [[0, 0], [1, 1]]",
               {"classification.gradient_modulation.point: unknown key"});
}

// ------------------------------------------------------------ overrides

TEST(SceneOverrides, NumberStringArrayTable) {
  Scene s = parse("[view]\nazimuth = 10\nwidth = 100\n",
                  {"view.azimuth=45.5", "volume.source=/data/a.nii", "view.background=[0.5, 0.5, 1]",
                   "view.width = 200", "compositing.mode=mip", "volume.window = [0, 100]",
                   "shading={ambient = 0.5, exponent = 10}", "crop.enabled=true"});
  EXPECT_EQ(s.view.azimuth, 45.5);
  EXPECT_EQ(s.volume.source, "/data/a.nii");  // not TOML: the raw text
  EXPECT_EQ(s.view.background, (Vec3d{0.5, 0.5, 1}));
  EXPECT_EQ(s.view.width, 200);
  EXPECT_EQ(s.compositing.mode, CompositeMode::Mip);
  EXPECT_EQ(s.volume.window, (std::array<double, 2>{0, 100}));
  EXPECT_EQ(s.shading.ambient, 0.5);
  EXPECT_EQ(s.shading.exponent, 10);
  EXPECT_EQ(s.shading.diffuse, 0.7);  // the replaced table's other keys: defaults
  EXPECT_TRUE(s.crop.enabled);
  // A quoted string and a string containing '='.
  EXPECT_EQ(parse("", {"volume.source=\"x y.nii\""}).volume.source, "x y.nii");
  EXPECT_EQ(parse("", {"volume.source=builtin:sphere?n=32&r=0.5"}).volume.source, "builtin:sphere?n=32&r=0.5");
  // Nested tables are created.
  EXPECT_EQ(parse("", {"classification.gradient_modulation.threshold=2"}).classification.gradient_modulation.threshold, 2);
  // Later overrides win.
  EXPECT_EQ(parse("", {"view.zoom=2", "view.zoom=3"}).view.zoom, 3);
}

TEST(SceneOverrides, ArrayOfTablesIndex) {
  const std::string two = "[[shading.lights]]\n[[shading.lights]]\ncolor = [0.5, 0.5, 0.5]\n";
  Scene s = parse(two, {"shading.lights.0.direction=[1,0,0]", "shading.lights.1.color=[1, 0, 0]",
                        "shading.lights.2.direction=[0, 1, 0]"});
  ASSERT_EQ(s.shading.lights.size(), 3u);
  EXPECT_EQ(s.shading.lights[0].direction, (Vec3d{1, 0, 0}));
  EXPECT_EQ(s.shading.lights[1].color, (Vec3d{1, 0, 0}));
  EXPECT_EQ(s.shading.lights[2].direction, (Vec3d{0, 1, 0}));
  // An absent array is created; clip planes at the root.
  Scene c = parse("", {"clip.0.distance=5", "clip.0.keep=outside", "clip.1.normal=[1, 0, 0]"});
  ASSERT_EQ(c.clip.size(), 2u);
  EXPECT_EQ(c.clip[0].distance, 5);
  EXPECT_EQ(c.clip[0].keep, ClipKeep::Outside);
  EXPECT_EQ(c.clip[1].normal, (Vec3d{1, 0, 0}));
  // Any array: a transfer-function point.
  Scene p = parse("[classification]\npoints = [[0, 0, 0, 0, 0], [1, 1, 1, 1, 1]]",
                  {"classification.points.1=[0.45, 0, 1, 0, 0]", "classification.points.2=[1, 1, 1, 1, 1]"});
  EXPECT_EQ(p.classification.points[1], (TfPoint{0.45, 0, 1, 0, 0}));
  // A gap is an error naming the override.
  std::string msg = error_of(two, {"shading.lights.3.direction=[1,0,0]"});
  EXPECT_NE(msg.find("override \"shading.lights.3.direction=[1,0,0]\""), std::string::npos) << msg;
  EXPECT_NE(msg.find("index 3"), std::string::npos) << msg;
  msg = error_of(two, {"shading.lights.first.direction=[1,0,0]"});
  EXPECT_NE(msg.find("not an index"), std::string::npos) << msg;
}

TEST(SceneOverrides, Malformed) {
  for (std::string bad : {"view.azimuth", "=3", " = 3", "view..azimuth=3", "view.=3", ".view=3"}) {
    std::string msg = error_of("", {bad});
    EXPECT_NE(msg.find("override \"" + bad + "\""), std::string::npos) << bad << " -> " << msg;
  }
  std::string msg = error_of("[view]\nwidth = 512", {"view.width.x=1"});
  EXPECT_NE(msg.find("override \"view.width.x=1\": view.width is integer 512, not a table"),
            std::string::npos) << msg;
}

TEST(SceneOverrides, ValuesAreValidatedAndNamed) {
  expect_error("", {"scene.toml (override \"view.azimuth=abc\"): view.azimuth: expected a number, got string \"abc\""},
               {"view.azimuth=abc"});
  expect_error("", {"override \"view.width=0\"", "view.width", "got 0"}, {"view.width=0"});
  expect_error("", {"override \"view.azimut=3\"", "view.azimut: unknown key", "view.azimuth"}, {"view.azimut=3"});
  expect_error("", {"override \"view={width = 0}\"", "view.width"}, {"view={width = 0}"});
  expect_error("", {"view.zoom", "nan"}, {"view.zoom=nan"});
}

// ------------------------------------------------------------ round trip

TEST(SceneRoundTrip, ParseOfOutputIsTheSameScene) {
  std::vector<Scene> scenes = {
      default_scene(),
      parse(kFull),
      parse("[classification]\ntable_file = \"tf.txt\"\norder = \"preintegrated\"\n[shading]\nlights = []\n"),
      parse("[crop]\nenabled = true\npreset = \"inverted-fence\"\nx = [1, 2]\n[volume]\nsource = 'we\"ird\\\\ name ünï.nii'\n"),
      parse("[[clip]]\nnormal = [1, 2, 3]\nthickness = 0.1\n[[clip]]\nnormal = [0.3, -0.7, 0.1]\n"),
      default_scene({"view.azimuth=0.1", "view.elevation=-1e-7", "view.zoom=3.0000000000000004",
                     "volume.max_mib=1e+300", "view.background=[0.3, 0.7, 0.1]",
                     "classification.points=[[0,0,0,0,0],[0.123456789012345678,0.1,0.2,0.3,0.4],[1,1,1,1,1]]",
                     "classification.gradient_modulation={mode = \"table\", points = [[0, 0], [0.1, 1]]}",
                     "compositing.mode=minip", "sampling.interpolation=nearest"}),
  };
  for (const Scene& s : scenes) {
    std::string text = scene_to_toml(s);
    SCOPED_TRACE(text);
    Scene back = parse_scene(text, "<round trip>");
    EXPECT_EQ(back, s);
    EXPECT_EQ(scene_to_toml(back), text);
  }
}

TEST(SceneRoundTrip, OutputIsReadable) {
  std::string text = scene_to_toml(default_scene());
  EXPECT_NE(text.find("ambient = 0.3\n"), std::string::npos) << text;  // shortest floats
  EXPECT_NE(text.find("azimuth = 30.0\n"), std::string::npos) << text;
  EXPECT_NE(text.find("mode = \"front-to-back\"\n"), std::string::npos) << text;
  EXPECT_NE(text.find("mask = 0x7ffffff\n"), std::string::npos) << text;
  EXPECT_NE(text.find("[[shading.lights]]"), std::string::npos) << text;
  EXPECT_EQ(text.find("window ="), std::string::npos) << text;  // unset optionals are left out
}

// ------------------------------------------------------------ one key list

// Two scenes that between them give every key a value other than its
// default (a preset makes the mask moot, table_file replaces points, nearest
// needs supersampling 1): what a round trip must carry. A is kFull with the
// rest of its keys set.
Scene every_key_a() {
  return parse(kFull, {"shading.lights.1.color=[0.5, 0.5, 0.5]", "crop.z=[1, 2]", "clip.0.normal=[0, 1, 2]",
                       "clip.1.distance=2", "clip.1.thickness=1", "clip.1.falloff=0.5", "clip.1.keep=outside"});
}
const char* const kEveryKeyB = R"(
[classification]
order = "preintegrated"
table_file = "tf.txt"
[sampling]
interpolation = "nearest"
[crop]
preset = "cross"
)";

// Every key of a TOML table, dotted, tables too; elements of arrays of tables
// as "name.0.key".
void all_keys(const toml::table& t, const std::string& prefix, std::set<std::string>& out) {
  for (auto&& [k, v] : t) {
    std::string key = prefix + std::string(k.str());
    out.insert(key);
    if (auto* sub = v.as_table()) all_keys(*sub, key + ".", out);
    else if (auto* a = v.as_array(); a && !a->empty() && a->get(0)->is_table())
      for (size_t i = 0; i < a->size(); ++i) all_keys(*a->get(i)->as_table(), key + "." + std::to_string(i) + ".", out);
  }
}

TEST(SceneKeys, TheKeysWrittenAreTheKeysTheReaderAsksFor) {
  std::set<std::string> written, asked;
  for (const Scene& s : {every_key_a(), parse(kEveryKeyB)}) {
    const std::string out = scene_to_toml(s);
    all_keys(toml::parse(out), "", written);
    for (const std::string& k : scene_keys_asked(out)) asked.insert(k);
  }
  EXPECT_EQ(written, asked);
  EXPECT_EQ(asked.size(), 68u);  // docs/scene.md's 51 value keys, a second light's 2 and clip's 5, 10 tables
}

// The toml++ node at dotted `key` of `root` removed.
void erase_key(toml::table& root, const std::string& key) {
  toml::node* cur = &root;
  std::string rest = key;
  for (size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1)) {
    const std::string part = rest.substr(0, dot);
    if (auto* t = cur->as_table()) cur = t->get(part);
    else cur = cur->as_array()->get(std::stoul(part));
  }
  cur->as_table()->erase(rest);
}

// A key read but not written would come back as its default: so every value
// key the reader asks for must, in one of the scenes, change the scene when it
// is left out of the written text; and the round trip must keep the scene.
TEST(SceneKeys, WriteBackCarriesEveryKey) {
  std::set<std::string> asked, carried;
  for (const Scene& s : {every_key_a(), parse(kEveryKeyB)}) {
    const std::string out = scene_to_toml(s);
    SCOPED_TRACE(out);
    EXPECT_EQ(parse_scene(out, "<round trip>"), s);
    for (const std::string& k : scene_keys_asked(out)) asked.insert(k);
    const toml::table written = toml::parse(out);
    std::set<std::string> keys;
    all_keys(written, "", keys);
    for (const std::string& k : keys) {
      toml::table without = written;
      erase_key(without, k);
      std::ostringstream os;
      os << without;
      try {
        if (!(parse_scene(os.str(), "<without " + k + ">") == s)) carried.insert(k);
      } catch (const InputError&) {
        carried.insert(k);  // required here
      }
    }
  }
  size_t values = 0;
  for (const std::string& k : asked) {
    auto next = asked.upper_bound(k);
    if (next != asked.end() && next->starts_with(k + ".")) continue;  // a table: its keys are checked
    ++values;
    EXPECT_TRUE(carried.count(k)) << k << ": read, but the write-back does not carry its value";
  }
  EXPECT_EQ(values, 58u);  // docs/scene.md's 51, a second light's 2 and clip's 5
}

// Every value key of a scene, dotted; keys in arrays of tables as "name.N.key".
void collect_keys(const toml::table& t, const std::string& prefix, std::set<std::string>& out) {
  for (auto&& [k, v] : t) {
    std::string key = prefix + std::string(k.str());
    if (auto* sub = v.as_table()) collect_keys(*sub, key + ".", out);
    else if (auto* a = v.as_array(); a && !a->empty() && a->get(0)->is_table())
      collect_keys(*a->get(0)->as_table(), key + ".N.", out);
    else out.insert(key);
  }
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(SceneDocs, EveryKeyIsDocumented) {
  Scene s = parse(kFull);
  s.clip[1].thickness.reset();
  std::set<std::string> keys;
  collect_keys(toml::parse(scene_to_toml(s)), "", keys);
  collect_keys(toml::parse(scene_to_toml(parse("[classification]\ntable_file = \"x\""))), "", keys);
  EXPECT_EQ(keys.size(), 51u);  // every key of docs/scene.md
  std::string doc = read_text(kDocs + "/scene.md");
  ASSERT_FALSE(doc.empty()) << kDocs;
  for (const auto& k : keys) EXPECT_NE(doc.find("| `" + k + "` |"), std::string::npos) << k;
}

TEST(SceneDocs, CompleteExampleParses) {
  std::string doc = read_text(kDocs + "/scene.md");
  size_t b = doc.find("## A complete example");
  ASSERT_NE(b, std::string::npos);
  b = doc.find("```toml\n", b);
  ASSERT_NE(b, std::string::npos);
  b += 8;
  std::string example = doc.substr(b, doc.find("```", b) - b);
  Scene s = parse_scene(example, "scene.md example");
  EXPECT_EQ(s.shading.lights.size(), 2u);
  EXPECT_EQ(s.clip.size(), 1u);
  // Complete: every key is given, so the resolved scene has nothing the example lacks.
  std::set<std::string> given, all;
  collect_keys(toml::parse(example), "", given);
  collect_keys(toml::parse(scene_to_toml(s)), "", all);
  EXPECT_EQ(given, all);
}

// ------------------------------------------------------------ files and syntax

TEST(SceneFiles, SyntaxErrorNamesLineAndColumn) {
  std::string msg = error_of("[view]\nazimuth = 30\nwidth = = 3\n");
  EXPECT_EQ(msg.rfind("scene.toml:3:", 0), 0u) << msg;
  msg = error_of("[view]\n[view]\n");  // redefinition
  EXPECT_EQ(msg.rfind("scene.toml:2:", 0), 0u) << msg;
}

TEST(SceneFiles, MissingFileIsAnInputError) {
  try {
    load_scene_file("/nonexistent/dir/scene.toml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/dir/scene.toml"), std::string::npos);
  }
  EXPECT_THROW(load_scene_file(kDocs), InputError);  // a directory
}

TEST(SceneFiles, ErrorsNameTheFile) {
  auto path = std::filesystem::temp_directory_path() / ("vpsim_scene_test_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(path) << "[view]\nzoom = -2\n";
  try {
    load_scene_file(path.string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path.string() + ": view.zoom: must be > 0, got -2");
  }
  Scene s = load_scene_file(path.string(), {"view.zoom=2"});
  EXPECT_EQ(s.view.zoom, 2);
  std::filesystem::remove(path);
}

TEST(SceneFiles, ExampleScenesLoad) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(kDocs + "/scenes")) {
    if (e.path().extension() != ".toml") continue;
    SCOPED_TRACE(e.path().string());
    EXPECT_NO_THROW(load_scene_file(e.path().string()));
    ++n;
  }
  EXPECT_GE(n, 3);
}

TEST(SceneCrop, PresetMasks) {
  EXPECT_EQ(crop_preset_mask(CropPreset::None), 0x7ffffffu);
  EXPECT_EQ(crop_preset_mask(CropPreset::SubVolume), 0x0002000u);
  EXPECT_EQ(crop_preset_mask(CropPreset::Fence), 0x2ebfebau);
  EXPECT_EQ(crop_preset_mask(CropPreset::InvertedFence), 0x5140145u);
  EXPECT_EQ(crop_preset_mask(CropPreset::Cross), 0x0417410u);
  EXPECT_EQ(crop_preset_mask(CropPreset::InvertedCross), 0x7be8befu);
  // Inversions are complements; the subvolume is the centre region (1 + 3 + 9 = 13).
  EXPECT_EQ(crop_preset_mask(CropPreset::Fence) ^ crop_preset_mask(CropPreset::InvertedFence), 0x7ffffffu);
  EXPECT_EQ(crop_preset_mask(CropPreset::Cross) ^ crop_preset_mask(CropPreset::InvertedCross), 0x7ffffffu);
  EXPECT_EQ(crop_preset_mask(CropPreset::SubVolume), 1u << 13);
}

}  // namespace
}  // namespace vpsim

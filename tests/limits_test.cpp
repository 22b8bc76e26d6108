// Limits and bad values: every size limit fails fast with an error naming
// it, before anything big is allocated; NaN and infinity are rejected where
// they enter (scene keys, volume data, table files), naming where they came
// from; extreme finite values give an input error or a finite image, never
// an internal error; and no NaN or infinity ever reaches an output image,
// whatever the compositing mode, classification order and volume.
#include <fcntl.h>
#include <nifti1_io.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "golden/arith/transfer.h"
#include "golden/volumes/volume.h"
#include "golden/frame/warp.h"
#include "tests/command_util.h"
#include "tests/input_error.h"
#include "tests/nifti_header.h"

namespace {

namespace fs = std::filesystem;
using namespace vpsim;

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- helpers -----------------------------------------------------------------

class LimitsFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("vpsim_limits_" + std::to_string(getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (HasFailure())
      std::cerr << "files kept in " << dir_ << "\n";
    else
      fs::remove_all(dir_);
  }

 public:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

 protected:
  fs::path dir_;
};

void write_bytes(const std::string& path, const void* data, size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), std::streamsize(size));
  ASSERT_TRUE(out.good()) << path;
}

using vpsim::test::slurp;

// A NIfTI-1 single file (.nii) written field by field: header, empty
// extension, then `data` (possibly none, for headers whose data would not fit).
void write_nifti1(const std::string& path, std::array<int, 3> dims, int datatype, int bitpix, const void* data,
                  size_t bytes, float slope = 0, float inter = 0) {
  nifti_1_header h = vpsim::test::plain_nifti1_header(dims, datatype, bitpix);
  h.scl_slope = slope;
  h.scl_inter = inter;
  std::vector<char> out(reinterpret_cast<const char*>(&h), reinterpret_cast<const char*>(&h) + sizeof h);
  out.resize(352, 0);
  if (data) out.insert(out.end(), static_cast<const char*>(data), static_cast<const char*>(data) + bytes);
  write_bytes(path, out.data(), out.size());
}

// What a run of the vpsim binary did.
using RunResult = vpsim::test::ExecResult;
RunResult run_vpsim(const fs::path& cwd, std::vector<std::string> args, unsigned timeout_s = 0) {
  return vpsim::test::vpsim_exec(cwd, std::move(args), timeout_s);
}

long own_max_rss_kb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

using vpsim::test::input_error_of;

void expect_input_error(const std::function<void()>& f, const std::vector<std::string>& named,
                        const std::string& what) {
  const std::string msg = input_error_of(f);
  for (const std::string& n : named) EXPECT_NE(msg.find(n), std::string::npos) << what << ": '" << n << "' not in: " << msg;
  EXPECT_EQ(msg.find('\n'), std::string::npos) << what << ": more than one line: " << msg;
}

// Every channel finite, colour >= 0, alpha in [0, 1].
::testing::AssertionResult all_finite(const Image& image, const char* what) {
  for (size_t i = 0; i < image.pixels.size(); ++i) {
    const arith::Rgba& p = image.pixels[i];
    const float c[4] = {p.r, p.g, p.b, p.a};
    for (int k = 0; k < 4; ++k)
      if (!std::isfinite(c[k]) || c[k] < 0.0f || (k == 3 && c[k] > 1.000001f))
        return ::testing::AssertionFailure() << what << " pixel (" << i % size_t(image.width) << ", "
                                             << i / size_t(image.width) << ") channel " << k << " = " << c[k];
  }
  return ::testing::AssertionSuccess();
}

struct Rendered {
  Image base_plane, image;
};

Rendered render(const Scene& scene, const Volume& volume, int threads = 1) {
  const FrameSetup frame = make_frame(scene, volume);
  Rendered r;
  r.base_plane = render_golden(frame, volume, threads).base_plane;
  r.image = warp_to_image(r.base_plane, frame);
  return r;
}

// The command's path from a scene to an image (tools/vpsim.cpp run_golden).
Rendered render_like_the_command(const Scene& scene) { return render(scene, load_scene_volume(scene)); }

Volume volume_of(std::array<int, 3> dims, int bits, const std::function<uint32_t(int, int, int)>& value,
                 std::array<double, 3> spacing = {1, 1, 1}) {
  Volume v;
  v.dims = dims;
  v.bits = bits;
  v.spacing = spacing;
  v.voxels.resize(v.voxel_count());
  for (int z = 0; z < dims[2]; ++z)
    for (int y = 0; y < dims[1]; ++y)
      for (int x = 0; x < dims[0]; ++x) v.voxels[v.index(x, y, z)] = uint16_t(std::min(value(x, y, z), v.max_value()));
  v.source = "memory";
  v.source_type = "builtin";
  v.window = {0, double(v.max_value())};
  v.source_range = v.window;
  return v;
}

const std::vector<std::string> kSmall = {"volume.source=\"builtin:sphere?n=12&bits=12\"", "view.width=24",
                                         "view.height=24"};

std::vector<std::string> small_with(std::vector<std::string> overrides) {
  std::vector<std::string> all = kSmall;
  all.insert(all.end(), overrides.begin(), overrides.end());
  return all;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& x : v) s += (s.empty() ? "" : " ") + x;
  return s;
}

// ---- volume size limit ---------------------------------------------------------

// Volume headers asking for far more than the limit fail at once, before the
// voxels are allocated: the process stays small and the error names the limit.
// Every reader in process; three through the command (each run of the binary
// costs a second or more under the sanitizers).
void write_huge_headers(const LimitsFiles& t) {
  write_bytes(t.path("huge_100000x100000x100000_uint8.raw"), "12345678", 8);
  write_bytes(t.path("tiny.bin"), "12345678", 8);
  write_nifti1(t.path("huge.nii"), {30000, 30000, 30000}, DT_FLOAT32, 32, nullptr, 0);
  const std::string nrrd =
      "NRRD0004\ntype: float\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\nendian: little\n\n";
  write_bytes(t.path("huge.nrrd"), nrrd.data(), nrrd.size());
}

TEST_F(LimitsFiles, HugeVolumesFailFastWithoutAllocatingInProcess) {
  write_huge_headers(*this);
  const long before = own_max_rss_kb();
  const auto start = std::chrono::steady_clock::now();
  for (const std::string& spec : {path("huge_100000x100000x100000_uint8.raw"),
                                  path("tiny.bin") + "?dims=65536x65536x65536&type=float32", path("huge.nii"),
                                  path("huge.nrrd"), std::string("builtin:sphere?n=100000"),
                                  std::string("builtin:marschner-lobb?n=2000"),
                                  std::string("builtin:noise?dims=2000000000x2000000000x2")})
    expect_input_error([&] { load_volume(spec); }, {spec, "over the limit of 268435456 bytes", "(max_bytes)"}, spec);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_LT(seconds, 10.0);
  EXPECT_LT(own_max_rss_kb() - before, 64 * 1024) << "kB of peak RSS grew while refusing";
}

TEST_F(LimitsFiles, HugeVolumesFailFastWithoutAllocating) {
  write_huge_headers(*this);
  struct Case {
    std::vector<std::string> args;
    std::string named;
  };
  const Case cases[] = {
      {{"--volume", path("huge.nii")}, "huge.nii"},
      {{"--volume", "builtin:sphere?n=100000"}, "builtin:sphere"},
      {{"--volume", "builtin:sphere?n=128", "-p", "volume.max_mib=1"}, "over the limit of 1048576 bytes"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = {"golden", "--out", "out"};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const RunResult r = run_vpsim(dir_, args);
    EXPECT_EQ(r.code, 2) << join(c.args) << ": " << r.err;
    EXPECT_EQ(r.err.rfind("vpsim: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("over the limit"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("(max_bytes)"), std::string::npos) << r.err;
    // Far below the smallest refused size (4 GiB); the binary's own
    // libraries take ~150 MB (more under AddressSanitizer).
    EXPECT_LT(r.max_rss_kb, 1024 * 1024) << join(c.args) << ": peak RSS " << r.max_rss_kb << " kB";
    EXPECT_LT(r.seconds, 60) << join(c.args);
    EXPECT_FALSE(fs::exists(dir_ / "out" / "image.png")) << join(c.args);
  }
}

TEST(VolumeLimit, ExactlyAtTheLimitLoads) {
  VolumeLoadOptions o;
  o.max_bytes = 16 * 16 * 16 * 2;
  EXPECT_NO_THROW(load_volume("builtin:sphere?n=16", o));
  o.max_bytes -= 1;
  expect_input_error([&] { load_volume("builtin:sphere?n=16", o); }, {"need 8192 bytes", "limit of 8191 bytes"},
                     "one byte over");
  // volume.max_mib beyond 2^44 MiB saturates instead of overflowing the conversion.
  EXPECT_NO_THROW(render_like_the_command(default_scene(small_with({"volume.max_mib=1e300"}))));
  // 12^3 voxels x 2 bytes = 3456 bytes = 27/8192 MiB exactly.
  EXPECT_NO_THROW(render_like_the_command(default_scene(small_with({"volume.max_mib=0.0032958984375"}))));
  expect_input_error([&] { render_like_the_command(default_scene(small_with({"volume.max_mib=0.00329589"}))); },
                     {"need 3456 bytes", "over the limit of 3455 bytes"}, "max_mib just below");
  expect_input_error([&] { render_like_the_command(default_scene(small_with({"volume.max_mib=0.001"}))); },
                     {"over the limit of 1048 bytes"}, "max_mib 0.001");
}

// ---- other size limits ---------------------------------------------------------

TEST(SceneLimit, EveryLimitNamesItsKey) {
  struct Case {
    std::vector<std::string> overrides;
    std::vector<std::string> named;
  };
  const std::string nine_lights = "shading.lights=[{},{},{},{},{},{},{},{},{}]";
  const std::string five_clips = "clip=[{},{},{},{},{}]";
  const Case cases[] = {
      {{"view.width=16385"}, {"view.width", "1..16384", "16385"}},
      {{"view.width=0"}, {"view.width", "1..16384"}},
      {{"view.height=100000"}, {"view.height", "1..16384"}},
      {{"view.height=-1"}, {"view.height"}},
      {{"sampling.supersampling=3"}, {"sampling.supersampling", "one of 1, 2, 4, 8", "3"}},
      {{"sampling.supersampling=16"}, {"sampling.supersampling", "16"}},
      {{"sampling.supersampling=0"}, {"sampling.supersampling"}},
      {{"classification.table_size=255"}, {"classification.table_size", "256..4096"}},
      {{"classification.table_size=4097"}, {"classification.table_size", "4097"}},
      {{"classification.preintegration_size=15"}, {"classification.preintegration_size", "16..1024"}},
      {{"classification.preintegration_size=1025"}, {"classification.preintegration_size", "1025"}},
      {{nine_lights}, {"shading.lights", "at most 8 lights", "9"}},
      {{five_clips}, {"clip", "at most 4 planes", "5"}},
      {{"shading.exponent=129"}, {"shading.exponent", "[1, 128]"}},
      {{"shading.exponent=0.5"}, {"shading.exponent"}},
      {{"shading.ambient=1000.5"}, {"shading.ambient", "<= 1000"}},
      {{"shading.diffuse=1e300"}, {"shading.diffuse", "<= 1000"}},
      {{"shading.specular=2000"}, {"shading.specular", "<= 1000"}},
      {{"volume.max_mib=0"}, {"volume.max_mib", "> 0"}},
      {{"compositing.early_termination=1.5"}, {"compositing.early_termination"}},
      {{"crop.mask=134217728"}, {"crop.mask"}},
      {{"classification.points=[[0,0,0,0,0]]"}, {"classification.points", "at least 2"}},
  };
  for (const Case& c : cases)
    expect_input_error([&] { default_scene(c.overrides); }, c.named, join(c.overrides));
  // At the limits, everything is accepted.
  EXPECT_NO_THROW(default_scene({"view.width=16384", "view.height=1", "sampling.supersampling=8",
                                 "classification.table_size=256", "classification.preintegration_size=1024",
                                 "shading.lights=[{},{},{},{},{},{},{},{}]", "clip=[{},{},{},{}]",
                                 "shading.exponent=128", "shading.ambient=1000", "shading.diffuse=1000",
                                 "shading.specular=1000"}));
}

TEST_F(LimitsFiles, TableFileMustHaveTableSizeRows) {
  std::string rows;
  for (int i = 0; i < 255; ++i) rows += "0.5 0.5 0.5 0.5\n";
  write_bytes(path("short.txt"), rows.data(), rows.size());
  rows += "0.5 0.5 0.5 0.5\n0.5 0.5 0.5 0.5\n";
  write_bytes(path("long.txt"), rows.data(), rows.size());
  expect_input_error([&] { read_tf_table_file(path("short.txt"), 256); }, {"short.txt", "expected 256 rows, found 255"},
                     "short");
  expect_input_error([&] { read_tf_table_file(path("long.txt"), 256); }, {"long.txt:257", "more than the expected 256"},
                     "long");
}

// The base plane is at most (Ni + Nk - 1) x (Nj + Nk - 1) for any view (the
// shear per slice is at most one voxel); make_frame checks it, and refuses a
// base plane beyond 16384^2 pixels (possible only for very long volumes).
TEST(BasePlaneLimit, BoundedByTheVolumeForAnyView) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  const Volume vol = volume_of({7, 11, 5}, 8, [](int x, int y, int z) { return uint32_t(x + y + z); }, {0.5, 1, 3});
  int checked = 0;
  for (int n = 0; n < 400; ++n) {
    Scene s = default_scene({"view.width=8", "view.height=8"});
    s.view.direction = Vec3d{u(rng), u(rng), u(rng)};
    if (n % 7 == 0) (*s.view.direction)[size_t(n % 3)] = 0;  // axis-aligned and diagonal views too
    if (n % 11 == 0) s.view.direction = Vec3d{1, n % 2 ? 1.0 : -1.0, 1};
    s.view.up = {u(rng), u(rng), u(rng)};
    if (std::abs((*s.view.direction)[0]) + std::abs((*s.view.direction)[1]) + std::abs((*s.view.direction)[2]) < 1e-3)
      continue;
    s.sampling.supersampling = 1 << (n % 4);
    FrameSetup f;
    try {
      f = make_frame(s, vol);
    } catch (const InputError&) {
      continue;  // up parallel to the direction, by chance
    }
    ++checked;
    EXPECT_LE(f.base_width, f.pdims[0] + f.pdims[2] - 1);
    EXPECT_LE(f.base_height, f.pdims[1] + f.pdims[2] - 1);
    EXPECT_GE(f.base_width, f.pdims[0]);
    EXPECT_GE(f.base_height, f.pdims[1]);
  }
  EXPECT_GT(checked, 300);
}

TEST(BasePlaneLimit, TooLargeABasePlaneIsAnInputError) {
  // 2 x 2 x 17000 voxels (136 kB) seen at 45 degrees: a ~16800^2 base plane.
  const Scene s = default_scene({"volume.source=\"builtin:sphere?dims=2x2x17000\"", "view.direction=[0.99,0.99,1]",
                                 "view.up=[0,1,0]", "view.width=16", "view.height=16"});
  const Volume vol = load_volume(s.volume.source);
  expect_input_error([&] { make_frame(s, vol); }, {"base plane", "2x2x17000", "over the limit of 268435456"},
                     "long volume");
}

// ---- NaN and infinity where they enter -------------------------------------------

// Every numeric scene key, scalar or inside an array, refuses nan, inf and
// -inf, naming the key.
TEST(NonFinite, EverySceneNumberIsRejectedNamingTheKey) {
  struct Key {
    std::string key;      // as overridden
    std::string pattern;  // the value with X for the bad number
    std::string named;    // the key the message names
  };
  const Key keys[] = {
      {"view.azimuth", "X", "view.azimuth"},
      {"view.elevation", "X", "view.elevation"},
      {"view.roll", "X", "view.roll"},
      {"view.zoom", "X", "view.zoom"},
      {"view.direction", "[X, 0, 1]", "view.direction"},
      {"view.direction", "[0, 0, X]", "view.direction"},
      {"view.up", "[0, X, 0]", "view.up"},
      {"view.background", "[0, 0, X]", "view.background"},
      {"volume.window", "[0, X]", "volume.window"},
      {"volume.window", "[X, 1]", "volume.window"},
      {"volume.spacing", "[1, X, 1]", "volume.spacing"},
      {"volume.max_mib", "X", "volume.max_mib"},
      {"classification.points", "[[0, 0, 0, 0, 0], [1, 1, 1, 1, X]]", "classification.points.1"},
      {"classification.points", "[[X, 0, 0, 0, 0], [1, 1, 1, 1, 1]]", "classification.points.0"},
      {"classification.reference_spacing", "X", "classification.reference_spacing"},
      {"classification.gradient_modulation.threshold", "X", "classification.gradient_modulation.threshold"},
      {"classification.gradient_modulation.points", "[[0, 0], [X, 1]]", "classification.gradient_modulation.points.1"},
      {"classification.gradient_modulation.points", "[[0, X], [1, 1]]", "classification.gradient_modulation.points.0"},
      {"shading.ambient", "X", "shading.ambient"},
      {"shading.diffuse", "X", "shading.diffuse"},
      {"shading.specular", "X", "shading.specular"},
      {"shading.exponent", "X", "shading.exponent"},
      {"shading.lights.0.direction", "[0, X, 1]", "shading.lights.0.direction"},
      {"shading.lights.0.color", "[X, 1, 1]", "shading.lights.0.color"},
      {"compositing.lmip_threshold", "X", "compositing.lmip_threshold"},
      {"compositing.early_termination", "X", "compositing.early_termination"},
      {"crop.x", "[X, 4]", "crop.x"},
      {"crop.y", "[0, X]", "crop.y"},
      {"crop.z", "[X, X]", "crop.z"},
      {"clip.0.normal", "[X, 0, 1]", "clip.0.normal"},
      {"clip.0.distance", "X", "clip.0.distance"},
      {"clip.0.thickness", "X", "clip.0.thickness"},
      {"clip.0.falloff", "X", "clip.0.falloff"},
  };
  int cases = 0;
  for (const Key& k : keys)
    for (const char* bad : {"nan", "inf", "-inf"}) {
      std::string value = k.pattern;
      for (size_t at; (at = value.find('X')) != std::string::npos;) value.replace(at, 1, bad);
      const std::string override_text = k.key + "=" + value;
      expect_input_error([&] { default_scene({override_text}); }, {k.named, "finite", override_text}, override_text);
      ++cases;
    }
  EXPECT_EQ(cases, 99);
}

TEST_F(LimitsFiles, NonFiniteVolumeDataIsRejectedNamingTheFileAndVoxel) {
  std::vector<float> f(4 * 4 * 4, 1.0f);
  f[21] = std::numeric_limits<float>::quiet_NaN();  // x=1, y=1, z=1
  write_bytes(path("nan_4x4x4_float32.raw"), f.data(), f.size() * 4);
  f[21] = 1.0f;
  f[63] = std::numeric_limits<float>::infinity();
  write_bytes(path("inf_4x4x4_float32.raw"), f.data(), f.size() * 4);
  std::vector<double> d(4 * 4 * 4, 2.0);
  d[0] = -kInf;
  write_bytes(path("d.bin"), d.data(), d.size() * 8);
  f[63] = 1.0f;
  f[5] = -std::numeric_limits<float>::infinity();
  write_nifti1(path("inf.nii"), {4, 4, 4}, DT_FLOAT32, 32, f.data(), f.size() * 4);
  f[5] = std::numeric_limits<float>::quiet_NaN();
  write_nifti1(path("nan.nii"), {4, 4, 4}, DT_FLOAT32, 32, f.data(), f.size() * 4);
  // A non-finite scl_slope or scl_inter means "no scaling" (NIfTI's rule
  // for slope 0, extended): the data is read as stored.
  std::vector<float> tens(64, 10.0f);
  write_nifti1(path("slope_inf.nii"), {4, 4, 4}, DT_FLOAT32, 32, tens.data(), tens.size() * 4,
               std::numeric_limits<float>::infinity(), 0);
  write_nifti1(path("inter_nan.nii"), {4, 4, 4}, DT_FLOAT32, 32, tens.data(), tens.size() * 4, 2,
               std::numeric_limits<float>::quiet_NaN());
  EXPECT_EQ(load_volume(path("slope_inf.nii")).source_range, (std::array<double, 2>{10, 10}));
  EXPECT_EQ(load_volume(path("inter_nan.nii")).source_range, (std::array<double, 2>{20, 20}));
  const std::string nrrd_header = "NRRD0004\ntype: float\ndimension: 3\nsizes: 4 4 4\nencoding: raw\nendian: little\n\n";
  std::string nrrd = nrrd_header;
  nrrd.append(reinterpret_cast<const char*>(f.data()), f.size() * 4);
  write_bytes(path("nan.nrrd"), nrrd.data(), nrrd.size());

  struct Case {
    std::string spec;
    std::vector<std::string> named;
  };
  const Case cases[] = {
      {path("nan_4x4x4_float32.raw"), {"nan_4x4x4_float32.raw", "1 non-finite value", "float32", "x=1, y=1, z=1"}},
      {path("inf_4x4x4_float32.raw"), {"inf_4x4x4_float32.raw", "non-finite", "x=3, y=3, z=3"}},
      {path("d.bin") + "?dims=4x4x4&type=float64", {"d.bin", "non-finite", "float64", "x=0, y=0, z=0"}},
      {path("inf.nii"), {"inf.nii", "non-finite", "x=1, y=1, z=0"}},
      {path("nan.nii"), {"nan.nii", "non-finite", "x=1, y=1, z=0"}},
      {path("nan.nrrd"), {"nan.nrrd", "non-finite", "x=1, y=1, z=0"}},
      // Non-finite settings in the spec itself.
      {path("d.bin") + "?dims=4x4x4&type=float64&window=0,inf", {"d.bin", "window"}},
      {path("d.bin") + "?dims=4x4x4&type=float64&spacing=1,nan,1", {"d.bin", "spacing"}},
      {"builtin:marschner-lobb?n=8&fm=nan", {"builtin:marschner-lobb", "fm=nan", "finite"}},
      {"builtin:sphere?n=8&r=inf", {"builtin:sphere", "r=inf", "finite"}},
      {"builtin:sphere?n=8&spacing=1,1,-inf", {"builtin:sphere", "spacing"}},
  };
  for (const Case& c : cases) expect_input_error([&] { load_volume(c.spec); }, c.named, c.spec);

  // Through the command: exit 2, one line naming the file, nothing written.
  const RunResult r = run_vpsim(dir_, {"golden", "--volume", path("nan.nii"), "--out", "out"});
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("nan.nii: 1 non-finite value(s)"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

TEST_F(LimitsFiles, NonFiniteTableFileValuesAreRejectedNamingFileAndLine) {
  int cases = 0;
  for (const char* bad : {"nan", "-nan", "inf", "-inf", "infinity", "1e400", "-1e400", "NAN"}) {
    std::string rows;
    for (int i = 0; i < 256; ++i) rows += i == 9 ? std::string("0.5 ") + bad + " 0.5 0.5\n" : "0.5 0.5 0.5 0.5\n";
    write_bytes(path("t.txt"), rows.data(), rows.size());
    expect_input_error([&] { read_tf_table_file(path("t.txt"), 256); }, {"t.txt:10"}, bad);
    // And through a scene, as the renderer reads it.
    Scene s = default_scene(small_with({"classification.table_file=\"" + path("t.txt") + "\"",
                                        "classification.table_size=256"}));
    expect_input_error([&] { render_like_the_command(s); }, {"t.txt:10"}, bad);
    ++cases;
  }
  EXPECT_EQ(cases, 8);
}

// ---- extreme finite values -------------------------------------------------------

// Each case is either refused with an input error naming the cause, or renders
// an image of finite values: never an internal error, never NaN.
TEST(ExtremeValues, InputErrorOrFiniteImage) {
  struct Case {
    std::vector<std::string> overrides;
    std::vector<std::string> error;  // empty: must render finite
  };
  const Case cases[] = {
      // Vectors of any finite non-zero length normalise.
      {{"view.direction=[1e-200,0,1e-200]"}, {}},
      {{"view.direction=[1e200,1e200,0]", "view.up=[0,0,1]"}, {}},
      {{"view.direction=[1e-300,1e-300,1e-300]", "view.up=[0,1e-300,0]"}, {}},
      {{"view.direction=[1e300,-1e300,1e300]", "view.up=[0,1e300,0]"}, {}},
      {{"view.direction=[1e-200,0,0]", "view.up=[1e200,0,0]"}, {"view.up", "parallel"}},
      {{"shading.lights.0.direction=[1e-300,0,0]"}, {}},
      {{"shading.lights.0.direction=[1e300,1e300,1e300]"}, {}},
      {{"clip.0.normal=[1e-300,0,0]"}, {}},
      {{"clip.0.normal=[1e300,1e300,0]"}, {}},
      // Clip distances beyond the 64-bit clip arithmetic.
      {{"clip.0.distance=1e300"}, {"clip.0", "exceed"}},
      {{"clip.0.distance=-1e300"}, {"clip.0", "exceed"}},
      {{"clip.0.distance=1e12"}, {"clip.0", "exceed"}},
      {{"clip.0.thickness=1e300"}, {"clip.0", "exceed"}},
      {{"clip.0.falloff=1e300"}, {"clip.0", "exceed"}},
      {{"clip.0.distance=-1e8", "clip.0.thickness=2e8", "clip.0.falloff=1e8"}, {}},
      {{"clip.0.distance=-1e9", "clip.0.thickness=2e9"}, {"clip.0", "exceed"}},
      {{"clip.0.distance=1e6"}, {}},
      // Crop bounds far outside the volume.
      {{"crop.enabled=true", "crop.x=[-1e300,1e300]", "crop.y=[1e300,1e300]", "crop.z=[-1e300,-1e300]"}, {}},
      {{"crop.enabled=true", "crop.preset=cross", "crop.x=[-1e18,5]", "crop.y=[2,1e18]", "crop.z=[3,4]"}, {}},
      // Zoom and spacing that make the warp singular or the gradients overflow.
      {{"view.zoom=1e-300"}, {"view.zoom", "singular"}},
      {{"view.zoom=1e300"}, {"view.zoom", "singular"}},
      {{"view.zoom=1e-6"}, {}},
      {{"view.zoom=1e6"}, {}},
      {{"volume.spacing=[1e-300,1,1]"}, {"spacing", "[1e-06, 1e+06] mm"}},
      {{"volume.spacing=[1e300,1,1]"}, {"spacing", "[1e-06, 1e+06] mm"}},
      {{"volume.spacing=[1e-40,1,1]"}, {"spacing", "[1e-06, 1e+06] mm"}},
      {{"volume.spacing=[1e-6,1,1e6]"}, {}},
      {{"volume.spacing=[1e6,1e6,1e6]", "classification.reference_spacing=5e-324"},
       {"opacity correction", "classification.reference_spacing", "exponent inf"}},
      {{"classification.reference_spacing=1e-300"}, {}},
      {{"classification.reference_spacing=1e300"}, {}},
      // Shading coefficients: large is fine up to the limit.
      {{"shading.ambient=1e300"}, {"shading.ambient", "<= 1000"}},
      {{"shading.specular=1e300"}, {"shading.specular", "<= 1000"}},
      {{"shading.ambient=1000", "shading.diffuse=1000", "shading.specular=1000", "shading.exponent=1",
        "shading.lights=[{direction=[0,0,1]},{direction=[1,0,0]},{direction=[0,1,0]},{direction=[-1,0,0]},"
        "{direction=[0,-1,0]},{direction=[1,1,1]},{direction=[-1,1,1]},{direction=[0,0,-1]}]"},
       {}},
      {{"shading.specular=1000", "shading.exponent=128"}, {}},
      // Other extremes.
      {{"view.azimuth=1e300", "view.elevation=-1e300", "view.roll=1e300"}, {}},
      {{"volume.max_mib=1e300"}, {}},
      {{"classification.gradient_modulation.mode=table", "classification.gradient_modulation.points=[[0,0],[1e-300,1]]"},
       {}},
      {{"classification.gradient_modulation.mode=table", "classification.gradient_modulation.points=[[0,0],[1e300,1]]"},
       {}},
      {{"classification.gradient_modulation.mode=step", "classification.gradient_modulation.threshold=1e300",
        "classification.gradient_modulation.diffuse=true", "classification.gradient_modulation.specular=true"},
       {}},
      {{"volume.window=[-1e300,1e300]"}, {}},
      {{"volume.window=[0.5,0.5000000001]"}, {}},
  };
  for (const Case& c : cases) {
    const std::string what = join(c.overrides);
    if (!c.error.empty()) {
      expect_input_error([&] { render_like_the_command(default_scene(small_with(c.overrides))); }, c.error, what);
      continue;
    }
    try {
      const Rendered r = render_like_the_command(default_scene(small_with(c.overrides)));
      EXPECT_TRUE(all_finite(r.base_plane, "base plane")) << what;
      EXPECT_TRUE(all_finite(r.image, "image")) << what;
    } catch (const std::exception& e) {
      ADD_FAILURE() << what << ": " << e.what();
    }
  }
}

// Normalising a tiny or huge vector gives exactly what the unit vector gives;
// crop bounds far outside the volume crop exactly as bounds at its edges.
TEST(ExtremeValues, ScaleOfVectorsAndCropBoundsChangesNoBit) {
  auto base = [](std::vector<std::string> o) {
    return render_like_the_command(default_scene(small_with(o))).base_plane.pixels;
  };
  auto same = [](const std::vector<arith::Rgba>& a, const std::vector<arith::Rgba>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(arith::Rgba)) == 0;
  };
  EXPECT_TRUE(same(base({"clip.0.normal=[1,0,0]", "clip.0.distance=1"}),
                   base({"clip.0.normal=[1e-300,0,0]", "clip.0.distance=1"})));
  EXPECT_TRUE(same(base({"clip.0.normal=[1,0,0]", "clip.0.distance=1"}),
                   base({"clip.0.normal=[1e300,0,0]", "clip.0.distance=1"})));
  EXPECT_TRUE(same(base({"crop.enabled=true", "crop.mask=0x2000", "crop.x=[-1,12]", "crop.y=[3,12]", "crop.z=[-1,4]"}),
                   base({"crop.enabled=true", "crop.mask=0x2000", "crop.x=[-1e300,1e300]", "crop.y=[3,1e30]",
                         "crop.z=[-1e18,4]"})));
}

// Random combinations of extreme values for the numeric keys: each gives an
// input error or a finite image.
TEST(ExtremeValues, RandomExtremeScenesNeverFailInternally) {
  const char* const scalars[] = {"view.azimuth", "view.elevation", "view.roll", "view.zoom",
                                 "classification.reference_spacing", "classification.gradient_modulation.threshold",
                                 "shading.ambient", "shading.diffuse", "shading.specular", "shading.exponent",
                                 "compositing.lmip_threshold", "compositing.early_termination", "clip.0.distance",
                                 "clip.0.thickness", "clip.0.falloff"};
  const char* const vectors[] = {"view.direction", "view.up", "volume.spacing", "shading.lights.0.direction",
                                 "clip.0.normal"};
  const char* const intervals[] = {"crop.x", "crop.y", "crop.z", "volume.window"};
  const double values[] = {0, 1, -1, 0.5, 1e-300, -1e-300, 1e-40, 1e-6, 1e6, 1e38, -1e38, 1e300, -1e300,
                           128, 1000, 5e-324, std::numeric_limits<double>::max(), -std::numeric_limits<double>::max()};
  const char* const modes[] = {"front-to-back", "back-to-front", "mip", "minip", "lmip"};
  // VPSIM_LIMITS_SEED=N explores other combinations (the default is fixed).
  const char* seed = std::getenv("VPSIM_LIMITS_SEED");
  std::mt19937 rng(seed ? unsigned(std::strtoul(seed, nullptr, 10)) : 20261212u);
  auto pick = [&](auto& list) -> decltype(list[0]) { return list[rng() % std::size(list)]; };
  auto num = [&] {
    std::ostringstream s;
    s.precision(17);
    s << pick(values);
    return s.str();
  };
  int errors = 0, finite = 0;
  for (int n = 0; n < 1000; ++n) {
    std::vector<std::string> o = {std::string("compositing.mode=") + pick(modes),
                                  std::string("crop.enabled=") + (n % 3 ? "false" : "true")};
    if (n % 4 == 0) o.push_back("classification.gradient_modulation.mode=step");
    for (int k = 0, count = 1 + int(rng() % 4); k < count; ++k) {
      switch (rng() % 3) {
        case 0: o.push_back(std::string(pick(scalars)) + "=" + num()); break;
        case 1: o.push_back(std::string(pick(vectors)) + "=[" + num() + "," + num() + "," + num() + "]"); break;
        default: o.push_back(std::string(pick(intervals)) + "=[" + num() + "," + num() + "]"); break;
      }
    }
    const std::string what = join(o);
    try {
      const Rendered r = render_like_the_command(default_scene(small_with(o)));
      ASSERT_TRUE(all_finite(r.base_plane, "base plane")) << what;
      ASSERT_TRUE(all_finite(r.image, "image")) << what;
      ++finite;
    } catch (const InputError&) {
      ++errors;
    } catch (const std::exception& e) {
      FAIL() << what << ": " << e.what();
    }
  }
  std::cout << finite << " finite images, " << errors << " input errors\n";
  EXPECT_GT(finite, 100);  // not everything refused
  EXPECT_GT(errors, 100);
}

// ---- no NaN ever reaches an output image -----------------------------------------

TEST(NoNaN, EveryModeAndOrderOnExtremeVolumes) {
  struct NamedVolume {
    const char* name;
    Volume volume;
  };
  const std::array<int, 3> d{9, 8, 7};
  const NamedVolume volumes[] = {
      {"zero", volume_of(d, 8, [](int, int, int) { return 0u; })},
      {"constant (zero gradient)", volume_of(d, 8, [](int, int, int) { return 200u; })},
      {"max 16-bit", volume_of(d, 16, [](int, int, int) { return 65535u; })},
      {"max 12-bit, anisotropic", volume_of(d, 12, [](int, int, int) { return 4095u; }, {0.25, 1, 4})},
      {"checker 0 / max (largest gradients)",
       volume_of(d, 16, [](int x, int y, int z) { return (x + y + z) % 2 ? 65535u : 0u; })},
      {"half 0 / half max", volume_of(d, 12, [](int x, int, int) { return x < 4 ? 0u : 4095u; })},
      {"noise 16-bit", make_builtin("builtin:noise?dims=9x8x7&bits=16")},
      {"sphere 8-bit, spacing 1e-6", make_builtin("builtin:sphere?n=8&spacing=1e-6,1e-6,1e-6")},
  };
  const char* const tfs[] = {
      "[[0,1,1,1,1],[1,1,1,1,1]]",                             // opaque white everywhere
      "[[0,1,1,1,0],[1,1,1,1,0]]",                             // fully transparent
      "[[0,0,0,0,1],[1,0,0,0,1]]",                             // opaque black
      "[[0,0,0,0,0],[0.5,0,0,0,0],[0.5000001,1,0.5,0,1],[1,1,1,1,1]]",  // a step to opaque
      "[[0,1,0,0,1],[0.5,0,1,0,0],[1,0,0,1,1]]",              // opaque at both ends, clear between
  };
  struct Mode {
    const char* mode;
    const char* order;
  };
  const Mode modes[] = {{"front-to-back", "post"}, {"front-to-back", "pre"}, {"front-to-back", "preintegrated"},
                        {"back-to-front", "post"}, {"back-to-front", "pre"}, {"mip", "post"},
                        {"minip", "post"},         {"lmip", "post"}};
  const std::vector<std::vector<std::string>> shadings = {
      {"shading.enabled=false"},
      {},  // the default Phong, one headlight
      {"shading.ambient=1000", "shading.diffuse=1000", "shading.specular=1000", "shading.exponent=128",
       "shading.lights=[{direction=[0,0,1]},{direction=[1,0,0]},{direction=[0,1,0]},{direction=[-1,0,0]},"
       "{direction=[0,-1,0]},{direction=[1,1,1]},{direction=[-1,-1,1]},{direction=[0,0,-1]}]"},
      {"shading.specular=1000", "shading.exponent=1", "shading.lights=[{direction=[0,0,-1]}]"},
  };
  // Rotated through the cases, so that each combination meets several.
  const std::vector<std::vector<std::string>> variants = {
      {},
      {"sampling.supersampling=8"},
      {"sampling.interpolation=nearest"},
      {"sampling.gradient=voxel-interpolated", "classification.gradient_modulation.mode=table",
       "classification.gradient_modulation.points=[[0,0],[0.001,1]]", "classification.gradient_modulation.diffuse=true",
       "classification.gradient_modulation.specular=true"},
      {"classification.gradient_modulation.mode=step", "classification.gradient_modulation.threshold=0.01",
       "compositing.early_termination=0.5", "classification.opacity_correction=false"},
      {"clip.0.normal=[1,1,0]", "clip.0.distance=-1", "clip.0.falloff=2", "crop.enabled=true",
       "crop.preset=inverted-cross", "crop.x=[2,5]", "crop.y=[2,5]", "crop.z=[2,4]"},
      {"classification.reference_spacing=1e-6", "sampling.supersampling=2", "view.direction=[1,1,1]"},
  };
  int renders = 0, variant = 0;
  for (const NamedVolume& v : volumes)
    for (const char* tf : tfs)
      for (const Mode& m : modes)
        for (const auto& shading : shadings) {
          std::vector<std::string> o = {"view.width=20", "view.height=16", std::string("compositing.mode=") + m.mode,
                                        std::string("classification.order=") + m.order,
                                        std::string("classification.points=") + tf,
                                        "classification.preintegration_size=32"};
          o.insert(o.end(), shading.begin(), shading.end());
          const auto& extra = variants[size_t(variant++) % variants.size()];
          o.insert(o.end(), extra.begin(), extra.end());
          const std::string what = std::string(v.name) + ": " + join(o);
          try {
            const Rendered r = render(default_scene(o), v.volume);
            ASSERT_TRUE(all_finite(r.base_plane, "base plane")) << what;
            ASSERT_TRUE(all_finite(r.image, "image")) << what;
            ++renders;
          } catch (const std::exception& e) {
            FAIL() << what << ": " << e.what();
          }
        }
  EXPECT_EQ(renders, 8 * 5 * 8 * 4);
}

// The full-size preintegration table over an opaque-and-clear TF, and the
// default scene at every mode, at its real size.
TEST(NoNaN, DefaultSceneEveryMode) {
  const Volume vol = make_builtin("builtin:marschner-lobb?n=32&bits=12");
  for (const char* o : {"compositing.mode=front-to-back", "compositing.mode=back-to-front", "compositing.mode=mip",
                        "compositing.mode=minip", "compositing.mode=lmip", "classification.order=pre",
                        "classification.order=preintegrated"}) {
    const Rendered r = render(default_scene({o, "view.width=96", "view.height=96",
                                             "classification.points=[[0,0,0,0,0],[0.49,1,1,1,0],[0.5,1,1,1,1],[1,1,1,1,1]]"}),
                              vol, 2);
    EXPECT_TRUE(all_finite(r.base_plane, "base plane")) << o;
    EXPECT_TRUE(all_finite(r.image, "image")) << o;
  }
}

// ---- the command refuses the same inputs --------------------------------------

TEST_F(LimitsFiles, CommandExits2OnEveryKindOfBadValue) {
  // One of each place a value is refused: the scene, the volume, the frame
  // set-up (every InputError takes the same way out of the command).
  const std::vector<std::vector<std::string>> cases = {
      {"-p", "classification.points=[[0,0,0,0,0],[1,1,1,1,nan]]"},
      {"-p", "volume.spacing=[1e-300,1,1]"},
      {"-p", "clip.0.distance=1e300"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = {"golden", "--volume", "builtin:sphere?n=8", "-p", "view.width=16", "-p",
                                     "view.height=16", "--out", "out"};
    args.insert(args.end(), c.begin(), c.end());
    const RunResult r = run_vpsim(dir_, args);
    EXPECT_EQ(r.code, 2) << c[1] << ": " << r.err;
    EXPECT_EQ(r.err.rfind("vpsim: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir_ / "out")) << c[1];
  }
}

// A FIFO would block the open until a writer came (and a device may never
// end): every file vpsim reads is refused, naming the path and what it is,
// before it is opened. Through the command with a 20 s alarm, so a
// regression fails instead of hanging the suite.
TEST_F(LimitsFiles, SpecialFilesAreRefusedBeforeOpening) {
  for (const char* name : {"fifo.nii", "fifo.raw", "fifo.toml", "table.txt", "hw.toml"})
    ASSERT_EQ(mkfifo(path(name).c_str(), 0600), 0) << name << ": " << std::strerror(errno);
  struct Case {
    std::vector<std::string> args;
    std::string named;
  };
  const std::vector<std::string> small = {"-p", "view.width=16", "-p", "view.height=16", "--out", "out"};
  const Case cases[] = {
      {{"golden", "--volume", path("fifo.nii")}, "fifo.nii: is a FIFO (named pipe), not a regular file"},
      {{"golden", "--volume", path("fifo.raw") + "?dims=2x2x2&type=uint8"}, "fifo.raw?dims=2x2x2&type=uint8: is a FIFO"},
      {{"golden", "--scene", path("fifo.toml")}, "fifo.toml: is a FIFO (named pipe), not a regular file"},
      {{"golden", "--volume", "builtin:sphere?n=8", "-p", "classification.table_file=\"" + path("table.txt") + "\""},
       "table.txt: is a FIFO (named pipe)"},
      {{"run", "--volume", "builtin:sphere?n=8", "--hw", path("hw.toml")}, "hw.toml: is a FIFO (named pipe)"},
      {{"golden", "--volume", "/dev/null?dims=2x2x2&type=uint8"}, "/dev/null?dims=2x2x2&type=uint8: is a character device"},
  };
  for (const Case& c : cases) {
    std::vector<std::string> args = c.args;
    args.insert(args.end(), small.begin(), small.end());
    const RunResult r = run_vpsim(dir_, args, 20);
    EXPECT_EQ(r.code, 2) << join(c.args) << ": " << (r.code == -1 ? "killed (blocked?)" : r.err);
    EXPECT_EQ(r.err.rfind("vpsim: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << join(c.args) << ": " << r.err;
    EXPECT_LT(r.seconds, 10) << join(c.args);
    EXPECT_FALSE(fs::exists(dir_ / "out")) << join(c.args);
  }
  // In process, where no open can block: a device, and directories (the
  // other readers refuse them with their own message, tested elsewhere).
  expect_input_error([] { load_volume("/dev/zero?dims=2x2x2&type=uint8"); }, {"/dev/zero", "character device"},
                     "/dev/zero");
  expect_input_error([] { load_volume("/dev/null.nrrd"); }, {"/dev/null.nrrd", "file not found"}, "no file");
  expect_input_error([&] { read_tf_table_file(dir_.string(), 256); }, {dir_.string(), "a directory"}, "table dir");
}

}  // namespace

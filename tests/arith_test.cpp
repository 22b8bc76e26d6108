// The shared scalar arithmetic (arith.h), the transfer-function tables
// (transfer.cpp) and the 2D warp (warp.cpp).
#include "golden/arith/arith.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <string>

#include "golden/input/errors.h"
#include "golden/arith/transfer.h"
#include "golden/frame/warp.h"

namespace vpsim {
namespace {

using arith::Rgba;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

void expect_rgba_eq(const Rgba& a, const Rgba& b) {
  EXPECT_EQ(a.r, b.r);
  EXPECT_EQ(a.g, b.g);
  EXPECT_EQ(a.b, b.b);
  EXPECT_EQ(a.a, b.a);
}
void expect_rgba_near(const Rgba& a, const Rgba& b, double tol) {
  EXPECT_NEAR(a.r, b.r, tol);
  EXPECT_NEAR(a.g, b.g, tol);
  EXPECT_NEAR(a.b, b.b, tol);
  EXPECT_NEAR(a.a, b.a, tol);
}

// ---------------------------------------------------------------- arith.h

TEST(Arith, WeightOfFixedPointFraction) {
  EXPECT_EQ(arith::weight_of(0), 0.0f);
  EXPECT_EQ(arith::weight_of(arith::kHalf), 0.5f);
  EXPECT_EQ(arith::weight_of(arith::kOne), 1.0f);
  EXPECT_EQ(arith::weight_of(1), std::ldexp(1.0f, -arith::kFracBits));
}

TEST(Arith, LerpAndBilinear) {
  EXPECT_EQ(arith::lerp(0.25f, 0.75f, 0.0f), 0.25f);
  EXPECT_EQ(arith::lerp(0.25f, 0.75f, 1.0f), 0.75f);
  EXPECT_EQ(arith::lerp(0.25f, 0.75f, 0.5f), 0.5f);
  EXPECT_EQ(arith::lerp(2.0f, -2.0f, 0.25f), 1.0f);
  // Corners, centre, and the fixed order: i first, then j.
  EXPECT_EQ(arith::bilinear(1, 2, 3, 4, 0, 0), 1.0f);
  EXPECT_EQ(arith::bilinear(1, 2, 3, 4, 1, 0), 2.0f);
  EXPECT_EQ(arith::bilinear(1, 2, 3, 4, 0, 1), 3.0f);
  EXPECT_EQ(arith::bilinear(1, 2, 3, 4, 1, 1), 4.0f);
  EXPECT_EQ(arith::bilinear(1, 2, 3, 4, 0.5f, 0.5f), 2.5f);
  const float v00 = 0.1f, v10 = 0.7f, v01 = 0.3f, v11 = 0.9f, wi = 0.37f, wj = 0.81f;
  EXPECT_EQ(arith::bilinear(v00, v10, v01, v11, wi, wj),
            arith::lerp(arith::lerp(v00, v10, wi), arith::lerp(v01, v11, wi), wj));
  const Rgba a{0.1f, 0.2f, 0.3f, 0.4f}, b{0.5f, 0.6f, 0.7f, 0.8f}, c{0, 1, 0, 1}, d{1, 0, 1, 0};
  const Rgba q = arith::bilinear(a, b, c, d, wi, wj);
  EXPECT_EQ(q.r, arith::bilinear(a.r, b.r, c.r, d.r, wi, wj));
  EXPECT_EQ(q.a, arith::bilinear(a.a, b.a, c.a, d.a, wi, wj));
}

TEST(Arith, BetweenSlicesAtZeroWeightIgnoresTheNextSlice) {
  EXPECT_EQ(arith::between_slices(0.3f, kNaN, 0.0f), 0.3f);
  EXPECT_EQ(arith::between_slices(0.3f, 0.5f, 0.5f), 0.4f);
  EXPECT_TRUE(std::isnan(arith::between_slices(0.3f, kNaN, 0.5f)));
  const Rgba b0{0.1f, 0.2f, 0.3f, 0.4f};
  expect_rgba_eq(arith::between_slices(b0, Rgba{kNaN, kNaN, kNaN, kNaN}, 0.0f), b0);
}

TEST(Arith, TableLookupClampsAndInterpolates) {
  const float t[4] = {10, 20, 40, 80};
  const float scale = 3.0f;  // value 1 -> index 3 (the last entry)
  EXPECT_EQ(arith::table_lookup(t, 4, -5.0f, scale), 10.0f);
  EXPECT_EQ(arith::table_lookup(t, 4, 0.0f, scale), 10.0f);
  EXPECT_EQ(arith::table_lookup(t, 4, kNaN, scale), 10.0f);
  EXPECT_EQ(arith::table_lookup(t, 4, 1.0f, scale), 80.0f);
  EXPECT_EQ(arith::table_lookup(t, 4, 7.0f, scale), 80.0f);
  EXPECT_EQ(arith::table_lookup(t, 4, std::numeric_limits<float>::infinity(), scale), 80.0f);
  EXPECT_EQ(arith::table_lookup(t, 4, 1.0f / 3.0f, scale), 20.0f);
  EXPECT_FLOAT_EQ(arith::table_lookup(t, 4, 0.5f, scale), 30.0f);  // index 1.5
  const Rgba rt[2] = {{0, 0, 0, 0}, {1, 1, 1, 1}};
  expect_rgba_eq(arith::table_lookup(rt, 2, 0.25f, 1.0f), Rgba{0.25f, 0.25f, 0.25f, 0.25f});
}

TEST(Arith, PreintegratedLookupAtEntriesIsTheEntry) {
  constexpr int n = 4;
  std::vector<Rgba> table(n * n);
  for (int back = 0; back < n; ++back)
    for (int front = 0; front < n; ++front)
      table[size_t(back * n + front)] = {float(front), float(back), float(front * 10 + back), 0.5f};
  const float scale = float(n - 1);  // value 1 -> last index
  for (int back = 0; back < n; ++back)
    for (int front = 0; front < n; ++front)
      expect_rgba_eq(arith::preintegrated_lookup(table.data(), n, float(front) / scale, float(back) / scale, scale),
                     table[size_t(back * n + front)]);
  // Clamped beyond the corners, NaN to entry 0, bilinear in between.
  expect_rgba_eq(arith::preintegrated_lookup(table.data(), n, -1.0f, kNaN, scale), table[0]);
  expect_rgba_eq(arith::preintegrated_lookup(table.data(), n, 5.0f, 5.0f, scale), table[n * n - 1]);
  expect_rgba_eq(arith::preintegrated_lookup(table.data(), n, 5.0f, -1.0f, scale), table[n - 1]);
  const Rgba mid = arith::preintegrated_lookup(table.data(), n, 0.5f / scale, 1.5f / scale, scale);
  EXPECT_FLOAT_EQ(mid.r, 0.5f);
  EXPECT_FLOAT_EQ(mid.g, 1.5f);
}

TEST(Arith, ShadePhong) {
  const arith::ShadingLight light{{0, 0, 1}, {1, 1, 1}};
  const arith::Material m{0.25f, 0.5f, 0.75f, 8};
  const arith::Vec3f view{0, 0, 1};
  const Rgba c{0.2f, 0.4f, 0.6f, 0.8f};
  // Zero gradient: ambient only, no NaN from normalising.
  const Rgba z = arith::shade_phong(c, {0, 0, 0}, &light, 1, m, view, {});
  expect_rgba_eq(z, Rgba{c.r * 0.25f, c.g * 0.25f, c.b * 0.25f, c.a});
  // n = -∇/|∇|: a gradient pointing at the light puts the normal away from
  // it, so no diffuse term (specular off here: see below).
  const arith::Material no_spec{0.25f, 0.5f, 0.0f, 8};
  expect_rgba_eq(arith::shade_phong(c, {0, 0, 2}, &light, 1, no_spec, view, {}), z);
  expect_rgba_eq(arith::shade_phong(c, {0.3f, -1, 2}, &light, 1, no_spec, view, {}), z);
  // A light behind the surface adds no specular either, although R = L here.
  expect_rgba_eq(arith::shade_phong(c, {0, 0, 2}, &light, 1, m, view, {}), z);
  // Facing the light and the viewer: full diffuse and specular.
  const Rgba lit = arith::shade_phong(c, {0, 0, -2}, &light, 1, m, view, {});
  EXPECT_FLOAT_EQ(lit.r, c.r * (0.25f + 0.5f) + 0.75f * c.a);
  EXPECT_EQ(lit.a, c.a);
  // Gradient modulation scales the diffuse and specular terms.
  const Rgba mod = arith::shade_phong(c, {0, 0, -2}, &light, 1, m, view, {1, 0, 0});
  expect_rgba_eq(mod, z);
}

TEST(Arith, CompositingOrdersAgree) {
  const Rgba s[3] = {{0.1f, 0.2f, 0.05f, 0.3f}, {0.3f, 0.1f, 0.2f, 0.5f}, {0.2f, 0.6f, 0.4f, 0.9f}};
  Rgba f2b, b2f;
  for (int n = 0; n < 3; ++n) arith::composite_front_to_back(f2b, s[n]);
  for (int n = 2; n >= 0; --n) arith::composite_back_to_front(b2f, s[n]);
  expect_rgba_near(f2b, b2f, 1e-6);
  // The closed form: alpha = 1 - Π(1 - α_i).
  EXPECT_NEAR(f2b.a, 1.0 - 0.7 * 0.5 * 0.1, 1e-6);
}

TEST(Arith, Crop) {
  EXPECT_EQ(arith::crop_digit(-1, 0, 10), 0);
  EXPECT_EQ(arith::crop_digit(0, 0, 10), 1);
  EXPECT_EQ(arith::crop_digit(10, 0, 10), 1);
  EXPECT_EQ(arith::crop_digit(11, 0, 10), 2);
  const unsigned centre_only = 1u << (1 + 3 * 1 + 9 * 1);
  EXPECT_TRUE(arith::crop_keeps(centre_only, 1, 1, 1));
  EXPECT_FALSE(arith::crop_keeps(centre_only, 0, 1, 1));
  EXPECT_FALSE(arith::crop_keeps(centre_only, 2, 2, 2));
  EXPECT_TRUE(arith::crop_keeps(0x7ffffff, 2, 2, 2));
  EXPECT_TRUE(arith::crop_keeps(1u << 26, 2, 2, 2));
}

TEST(Arith, ClipPlanes) {
  arith::ClipRegisters slab;
  slab.slab = true;
  slab.lo = 100;
  slab.hi = 200;
  EXPECT_EQ(arith::clip_beyond(slab, 150), 0);
  EXPECT_EQ(arith::clip_beyond(slab, 100), 0);
  EXPECT_EQ(arith::clip_beyond(slab, 200), 0);
  EXPECT_EQ(arith::clip_beyond(slab, 90), 10);
  EXPECT_EQ(arith::clip_beyond(slab, 230), 30);
  slab.keep_inside = false;
  EXPECT_EQ(arith::clip_beyond(slab, 90), 0);
  EXPECT_EQ(arith::clip_beyond(slab, 230), 0);
  EXPECT_EQ(arith::clip_beyond(slab, 110), 10);  // nearer edge
  EXPECT_EQ(arith::clip_beyond(slab, 170), 30);

  arith::ClipRegisters half;
  half.lo = 100;
  EXPECT_EQ(arith::clip_beyond(half, 100), 0);
  EXPECT_EQ(arith::clip_beyond(half, 1000), 0);
  EXPECT_EQ(arith::clip_beyond(half, 40), 60);
  half.keep_inside = false;
  EXPECT_EQ(arith::clip_beyond(half, 40), 0);
  EXPECT_EQ(arith::clip_beyond(half, 160), 60);

  half.coeff[0] = 2;
  half.coeff[2] = -1;
  half.constant = 5;
  EXPECT_EQ(arith::clip_distance(half, 10, 99, 3), 5 + 20 - 3);

  EXPECT_EQ(arith::clip_weight(0, 0), 1.0f);
  EXPECT_EQ(arith::clip_weight(1, 0), 0.0f);  // hard edge
  EXPECT_EQ(arith::clip_weight(0, 40), 1.0f);
  EXPECT_EQ(arith::clip_weight(10, 40), 0.75f);
  EXPECT_EQ(arith::clip_weight(20, 40), 0.5f);
  EXPECT_EQ(arith::clip_weight(40, 40), 0.0f);
  EXPECT_EQ(arith::clip_weight(99, 40), 0.0f);
}

// ------------------------------------------------------------ transfer.cpp

std::vector<TfPoint> ramp_tf() {
  return {{0.2, 1, 0, 0, 0}, {0.5, 0, 1, 0, 0.5}, {0.8, 0, 0, 1, 1}};
}

TEST(Transfer, EvaluateAtPointsBetweenAndOutside) {
  const auto tf = ramp_tf();
  for (const auto& p : tf) {
    const auto v = evaluate_tf(tf, p.value);
    EXPECT_EQ(v, (std::array<double, 4>{p.r, p.g, p.b, p.a}));
  }
  const auto mid = evaluate_tf(tf, 0.35);
  EXPECT_NEAR(mid[0], 0.5, 1e-12);
  EXPECT_NEAR(mid[1], 0.5, 1e-12);
  EXPECT_NEAR(mid[3], 0.25, 1e-12);
  EXPECT_NEAR(evaluate_tf(tf, 0.65)[3], 0.75, 1e-12);
  EXPECT_EQ(evaluate_tf(tf, 0.0), (std::array<double, 4>{1, 0, 0, 0}));
  EXPECT_EQ(evaluate_tf(tf, -3.0), (std::array<double, 4>{1, 0, 0, 0}));
  EXPECT_EQ(evaluate_tf(tf, 1.0), (std::array<double, 4>{0, 0, 1, 1}));
  EXPECT_EQ(evaluate_tf(tf, std::nan("")), (std::array<double, 4>{1, 0, 0, 0}));
  // A single point is a constant.
  EXPECT_EQ(evaluate_tf({{0.5, 0.1, 0.2, 0.3, 0.4}}, 0.9), (std::array<double, 4>{0.1, 0.2, 0.3, 0.4}));
  // Two points at the same value make a step.
  const std::vector<TfPoint> step{{0, 0, 0, 0, 0}, {0.5, 0, 0, 0, 0}, {0.5, 1, 1, 1, 1}, {1, 1, 1, 1, 1}};
  EXPECT_EQ(evaluate_tf(step, 0.49)[3], 0.0);
  EXPECT_EQ(evaluate_tf(step, 0.5)[3], 1.0);
  EXPECT_THROW(evaluate_tf({}, 0.5), InternalError);
}

TEST(Transfer, SampleTfAtEntryValues) {
  const auto tf = ramp_tf();
  const auto s = sample_tf(tf, 11);
  ASSERT_EQ(s.size(), 11u);
  for (int n = 0; n < 11; ++n) EXPECT_EQ(s[size_t(n)], evaluate_tf(tf, n / 10.0));
  EXPECT_EQ(s.front(), evaluate_tf(tf, 0.0));
  EXPECT_EQ(s.back(), evaluate_tf(tf, 1.0));
}

TEST(Transfer, ClassificationTableOpacityCorrection) {
  const std::vector<std::array<double, 4>> rgba{{1, 0.5, 0.25, 0}, {0.2, 0.4, 0.6, 0.3}, {1, 1, 1, 1}, {0.9, 0.8, 0.7, 0.77}};
  const auto one = build_classification_table(rgba, 1.0);
  const auto two = build_classification_table(rgba, 2.0);
  const auto half = build_classification_table(rgba, 0.5);
  ASSERT_EQ(one.size(), rgba.size());
  for (size_t n = 0; n < rgba.size(); ++n) {
    const auto& c = rgba[n];
    EXPECT_EQ(one[n].a, float(c[3]));  // identity, not 1 - (1 - a)^1
    const double a2 = 1 - (1 - c[3]) * (1 - c[3]);
    EXPECT_EQ(two[n].a, float(a2));
    EXPECT_EQ(two[n].r, float(c[0] * a2));  // associated
    EXPECT_EQ(two[n].g, float(c[1] * a2));
    EXPECT_EQ(two[n].b, float(c[2] * a2));
    EXPECT_NEAR(half[n].a, 1 - std::sqrt(1 - c[3]), 1e-7);
    EXPECT_LE(half[n].a, one[n].a);
    EXPECT_GE(two[n].a, one[n].a);
  }
  EXPECT_EQ(two[0].r, 0.0f);  // transparent stays black
  EXPECT_EQ(two[2].a, 1.0f);  // opaque stays opaque
}

class TableFile : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) {
    const std::string path = ::testing::TempDir() + "vpsim_arith_test_" + name + ".txt";
    std::ofstream(path) << text;
    return path;
  }
  // The InputError message for reading `text` as a table of `size` rows.
  std::string error(const std::string& name, const std::string& text, int size) {
    const std::string path = write(name, text);
    try {
      read_tf_table_file(path, size);
    } catch (const InputError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no error for " << name;
    return "";
  }
};

TEST_F(TableFile, Parses) {
  const std::string path = write("good", "# r g b a\n\n0 0 0 0\n  0.5 0.25 1 1e-1  \n# interior comment\n1 1 1 1 # trailing\r\n");
  const auto rows = read_tf_table_file(path, 3);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], (std::array<double, 4>{0, 0, 0, 0}));
  EXPECT_EQ(rows[1], (std::array<double, 4>{0.5, 0.25, 1, 0.1}));
  EXPECT_EQ(rows[2], (std::array<double, 4>{1, 1, 1, 1}));
}

TEST_F(TableFile, Errors) {
  const std::string missing = ::testing::TempDir() + "vpsim_arith_test_does_not_exist.txt";
  try {
    read_tf_table_file(missing, 2);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos);
  }
  auto expect_at = [](const std::string& msg, const std::string& where) {
    EXPECT_NE(msg.find(where), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  };
  const std::string dir = ::testing::TempDir() + "vpsim_arith_test_";
  expect_at(error("few", "0 0 0 0\n1 1 1 1\n", 3), dir + "few.txt:2:");
  expect_at(error("many", "0 0 0 0\n# c\n1 1 1 1\n1 1 1 1\n", 2), dir + "many.txt:4:");
  expect_at(error("word", "0 0 0 0\n0 x 0 0\n", 2), dir + "word.txt:2:");
  expect_at(error("suffix", "0 0 0 0.5abc\n0 0 0 0\n", 2), dir + "suffix.txt:1:");
  expect_at(error("range", "0 0 0 0\n\n0 0 1.5 0\n", 2), dir + "range.txt:3:");
  expect_at(error("negative", "0 -0.1 0 0\n0 0 0 0\n", 2), dir + "negative.txt:1:");
  expect_at(error("nan", "0 0 0 0\nnan 0 0 0\n", 2), dir + "nan.txt:2:");
  expect_at(error("inf", "inf 0 0 0\n0 0 0 0\n", 2), dir + "inf.txt:1:");
  expect_at(error("three", "0 0 0\n0 0 0 0\n", 2), dir + "three.txt:1:");
  expect_at(error("five", "0 0 0 0 0\n0 0 0 0\n", 2), dir + "five.txt:1:");
  expect_at(error("empty", "", 2), dir + "empty.txt:");
}

TEST(Transfer, GmTable) {
  const std::vector<std::array<double, 2>> pts{{0.1, 0}, {0.5, 1}, {2.0, 0.25}};
  const auto t = build_gm_table(pts);
  ASSERT_EQ(int(t.size()), kGmTableSize);
  const double g_max = 2.0;
  auto g_of = [&](int n) { return g_max * n / (kGmTableSize - 1); };
  auto expected = [&](double g) {
    if (g <= 0.1) return 0.0;
    if (g <= 0.5) return (g - 0.1) / 0.4;
    return 1.0 + (g - 0.5) / 1.5 * (0.25 - 1.0);
  };
  for (int n = 0; n < kGmTableSize; ++n) EXPECT_NEAR(t[size_t(n)], expected(g_of(n)), 1e-6) << n;
  EXPECT_EQ(t[0], 0.0f);       // clamped below the first point
  EXPECT_EQ(t.back(), 0.25f);  // the last point
  // A single point: constant.
  for (float f : build_gm_table({{0, 0.5}})) EXPECT_EQ(f, 0.5f);
}

// Brute-force emission–absorption along a linear segment: many exact
// homogeneous steps along the path itself (no value grid).
std::array<double, 4> reference_segment(const std::vector<TfPoint>& tf, double sf, double sb, double len) {
  constexpr int n = 200000;
  double t = 1, c[3] = {0, 0, 0};
  for (int q = 0; q < n; ++q) {
    const auto v = evaluate_tf(tf, sf + (sb - sf) * (q + 0.5) / n);
    const double p = std::exp(std::log(1 - std::min(v[3], 1 - 1e-6)) * len / n);
    for (int ch = 0; ch < 3; ++ch) c[ch] += t * (1 - p) * v[size_t(ch)];
    t *= p;
  }
  return {c[0], c[1], c[2], 1 - t};
}

TEST(Preintegration, DiagonalIsTheClassificationTable) {
  const auto tf = ramp_tf();
  for (double e : {1.0, 0.5, 2.0}) {
    const int size = 64;
    const auto pre = build_preintegration_table(tf, size, e);
    const auto cls = build_classification_table(sample_tf(tf, size), e);
    ASSERT_EQ(pre.size(), size_t(size * size));
    for (int n = 0; n < size; ++n) expect_rgba_eq(pre[size_t(n * size + n)], cls[size_t(n)]);
  }
}

TEST(Preintegration, ConstantTfEverywhereEqualsClassification) {
  const std::vector<TfPoint> tf{{0, 0.2, 0.6, 1.0, 0.3}, {1, 0.2, 0.6, 1.0, 0.3}};
  for (double e : {1.0, 3.0}) {
    const auto pre = build_preintegration_table(tf, 32, e);
    const auto cls = build_classification_table(sample_tf(tf, 32), e);
    for (const Rgba& v : pre) expect_rgba_near(v, cls[0], 1e-6);
  }
}

TEST(Preintegration, MatchesBruteForceAndIsOrdered) {
  // Colour changes along the ramp, so order matters: front is in front.
  const auto tf = ramp_tf();
  const int size = 256;
  const auto pre = build_preintegration_table(tf, size, 1.5);
  for (auto [f, b] : {std::pair{0, 255}, {255, 0}, {40, 200}, {200, 40}, {100, 101}, {128, 127}, {60, 90}}) {
    const auto ref = reference_segment(tf, f / 255.0, b / 255.0, 1.5);
    const Rgba& v = pre[size_t(b * size + f)];
    EXPECT_NEAR(v.r, ref[0], 2e-5) << f << " " << b;
    EXPECT_NEAR(v.g, ref[1], 2e-5) << f << " " << b;
    EXPECT_NEAR(v.b, ref[2], 2e-5) << f << " " << b;
    EXPECT_NEAR(v.a, ref[3], 2e-5) << f << " " << b;
  }
  // Low to high: the red-green front is seen; high to low: the opaque blue.
  EXPECT_GT(pre[size_t(255 * size + 0)].g, pre[size_t(0 * size + 255)].g);
  EXPECT_GT(pre[size_t(0 * size + 255)].b, pre[size_t(255 * size + 0)].b);
  // Opacity does not depend on direction.
  EXPECT_NEAR(pre[size_t(255 * size + 0)].a, pre[size_t(0 * size + 255)].a, 1e-6);
}

TEST(Preintegration, LongerSegmentsAreMoreOpaque) {
  const auto tf = ramp_tf();
  const int size = 48;
  const auto t1 = build_preintegration_table(tf, size, 1.0);
  const auto t2 = build_preintegration_table(tf, size, 2.0);
  const auto t4 = build_preintegration_table(tf, size, 4.0);
  for (size_t n = 0; n < t1.size(); ++n) {
    EXPECT_GE(t2[n].a, t1[n].a);
    EXPECT_GE(t4[n].a, t2[n].a);
    EXPECT_LE(t4[n].a, 1.0f);
  }
  // Where the TF has opacity the increase is strict.
  EXPECT_GT(t2[size_t(30 * size + 30)].a, t1[size_t(30 * size + 30)].a);
  EXPECT_GT(t2[size_t(47 * size + 0)].a, t1[size_t(47 * size + 0)].a);
}

TEST(Preintegration, ThinOpaqueFeatureKeepsItsExactDepth) {
  // An opaque spike 1e-4 wide, far narrower than a table interval (1/15) or
  // a fine cell, with α reaching 1 (the log singularity of τ). Its optical
  // depth per unit of value is w ∫_0^1 -ln(max(1 - a, ε)) da = w (1 - ε) with
  // w = 1e-4 and ε = 1e-6, which a segment across it must pick up in full;
  // a sample at an entry sees nothing.
  const std::vector<TfPoint> tf{{0, 1, 1, 1, 0}, {0.5 - 5e-5, 1, 1, 1, 0}, {0.5, 0.5, 0.25, 1, 1},
                                {0.5 + 5e-5, 1, 1, 1, 0}, {1, 1, 1, 1, 0}};
  const int size = 16;
  for (double len : {1.0, 3.0}) {
    const auto pre = build_preintegration_table(tf, size, len);
    for (auto [f, b] : {std::pair{0, 15}, {15, 0}, {7, 8}, {8, 7}}) {
      const double depth = 1e-4 * (1 - 1e-6) * len / (std::abs(b - f) / 15.0);
      const double alpha = -std::expm1(-depth);
      EXPECT_NEAR(pre[size_t(b * size + f)].a, alpha, alpha * 1e-6) << f << " " << b;
    }
    EXPECT_EQ(pre[size_t(7 * size + 7)].a, 0.0f);
    EXPECT_EQ(pre[size_t(6 * size + 0)].a, 0.0f);  // a segment that misses it
  }
}

TEST(Preintegration, BuildTimeAtSize256) {
  const auto tf = ramp_tf();
  const auto t0 = std::chrono::steady_clock::now();
  const auto a = build_preintegration_table(tf, 256, 1.0);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const auto b = build_preintegration_table(tf, 256, 1.0);
  for (size_t n = 0; n < a.size(); ++n) expect_rgba_eq(a[n], b[n]);  // deterministic under threads
  RecordProperty("build_ms", std::to_string(ms));
  std::printf("preintegration table 256x256: %.1f ms\n", ms);
  EXPECT_LT(ms, 2000.0);  // generous: sanitizer builds
}

// ---------------------------------------------------------------- warp.cpp

Image random_base(int w, int h, bool opaque, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  Image img(w, h);
  for (auto& p : img.pixels) {
    p.a = opaque ? 1.0f : u(rng);
    p.r = u(rng) * p.a;
    p.g = u(rng) * p.a;
    p.b = u(rng) * p.a;
  }
  return img;
}

FrameSetup warp_frame(int w, int h, Affine2 a, std::array<float, 3> bg = {0, 0, 0}) {
  FrameSetup f;
  f.image_width = w;
  f.image_height = h;
  f.base_to_image = a;
  f.background = bg;
  return f;
}

Affine2 translation(double dx, double dy) {
  Affine2 a;
  a.m = {1, 0, dx, 0, 1, dy};
  return a;
}

TEST(Warp, IdentityReproducesAnOpaqueBase) {
  const Image base = random_base(13, 9, true, 1);
  const Image out = warp_to_image(base, warp_frame(13, 9, Affine2{}));
  ASSERT_EQ(out.width, 13);
  ASSERT_EQ(out.height, 9);
  for (size_t n = 0; n < base.pixels.size(); ++n) expect_rgba_eq(out.pixels[n], base.pixels[n]);
}

TEST(Warp, CompositesOverTheBackground) {
  const Image base = random_base(8, 8, false, 2);
  const std::array<float, 3> bg{0.2f, 0.4f, 0.6f};
  const Image out = warp_to_image(base, warp_frame(8, 8, Affine2{}, bg));
  for (size_t n = 0; n < base.pixels.size(); ++n) {
    const Rgba& c = base.pixels[n];
    expect_rgba_eq(out.pixels[n], Rgba{c.r + (1 - c.a) * bg[0], c.g + (1 - c.a) * bg[1], c.b + (1 - c.a) * bg[2], 1});
  }
}

TEST(Warp, IntegerTranslationShiftsExactly) {
  const Image base = random_base(10, 7, false, 3);
  const std::array<float, 3> bg{0.5f, 0.25f, 0.125f};
  const Image out = warp_to_image(base, warp_frame(16, 12, translation(3, -2), bg));
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 16; ++x) {
      const int u = x - 3, v = y + 2;
      const bool inside = u >= 0 && u < 10 && v >= 0 && v < 7;
      const Rgba c = inside ? base.at(u, v) : Rgba{};
      const float t = 1 - c.a;
      expect_rgba_eq(out.at(x, y), Rgba{c.r + t * bg[0], c.g + t * bg[1], c.b + t * bg[2], 1});
    }
  }
}

TEST(Warp, HalfPixelTranslationAveragesNeighbours) {
  const Image base = random_base(6, 4, false, 4);
  const Image out = warp_to_image(base, warp_frame(7, 4, translation(0.5, 0)));
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 7; ++x) {
      // Pixel x samples u = x - 0.5: halfway between texels x-1 and x, with
      // zero (transparent) texels beyond the edges.
      const Rgba l = x >= 1 ? base.at(x - 1, y) : Rgba{}, r = x < 6 ? base.at(x, y) : Rgba{};
      const Rgba& o = out.at(x, y);
      EXPECT_FLOAT_EQ(o.r, (l.r + r.r) / 2);  // background black
      EXPECT_FLOAT_EQ(o.g, (l.g + r.g) / 2);
      EXPECT_FLOAT_EQ(o.b, (l.b + r.b) / 2);
      EXPECT_EQ(o.a, 1.0f);
    }
  }
}

TEST(Warp, OutsideIsBackground) {
  const Image base = random_base(4, 4, true, 5);
  const std::array<float, 3> bg{0.1f, 0.2f, 0.3f};
  // Scale by 2 about the origin, then move the base far right: the left of
  // the image sees nothing, and neither does anything beyond the base.
  Affine2 a;
  a.m = {2, 0, 20, 0, 2, 0};
  const Image out = warp_to_image(base, warp_frame(40, 12, a, bg));
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 40; ++x) {
      const double u = (x - 20) / 2.0, v = y / 2.0;
      if (u <= -1 || u >= 4 || v >= 4) expect_rgba_eq(out.at(x, y), Rgba{bg[0], bg[1], bg[2], 1});
    }
  }
  expect_rgba_eq(out.at(20, 0), base.at(0, 0));
  expect_rgba_eq(out.at(26, 6), base.at(3, 3));
  // An image the base plane never reaches.
  for (const Rgba& p : warp_to_image(base, warp_frame(5, 5, translation(-100, 1e9), bg)).pixels)
    expect_rgba_eq(p, Rgba{bg[0], bg[1], bg[2], 1});
}

Affine2 compose(const Affine2& a, const Affine2& b) {  // a after b
  const auto& p = a.m;
  const auto& q = b.m;
  Affine2 r;
  r.m = {p[0] * q[0] + p[1] * q[3], p[0] * q[1] + p[1] * q[4], p[0] * q[2] + p[1] * q[5] + p[2],
         p[3] * q[0] + p[4] * q[3], p[3] * q[1] + p[4] * q[4], p[3] * q[2] + p[4] * q[5] + p[5]};
  return r;
}

TEST(Warp, AffineInverse) {
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int n = 0; n < 1000; ++n) {
    Affine2 a;
    for (double& v : a.m) v = u(rng);
    const double det = a.m[0] * a.m[4] - a.m[1] * a.m[3];
    if (std::abs(det) < 0.1) continue;  // keep the test about the algebra, not conditioning
    for (const Affine2& id : {compose(a.inverse(), a), compose(a, a.inverse())}) {
      const Affine2 e;
      for (int k = 0; k < 6; ++k) EXPECT_NEAR(id.m[size_t(k)], e.m[size_t(k)], 1e-12);
    }
  }
  Affine2 singular;
  singular.m = {1, 2, 3, 2, 4, 5};
  EXPECT_THROW(singular.inverse(), InternalError);
  EXPECT_THROW(warp_to_image(Image(2, 2), warp_frame(2, 2, singular)), InternalError);
}

TEST(Warp, RotatedLargeWarpIsDeterministic) {
  const Image base = random_base(400, 380, false, 7);
  Affine2 a;
  const double c = std::cos(0.4) * 1.2, s = std::sin(0.4) * 1.2;
  a.m = {c, -s, 150, s, c, -40};
  const FrameSetup f = warp_frame(512, 512, a, {0.1f, 0.1f, 0.1f});
  const auto t0 = std::chrono::steady_clock::now();
  const Image x = warp_to_image(base, f);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("warp 512x512: %.2f ms\n", ms);
  const Image y = warp_to_image(base, f);
  for (size_t n = 0; n < x.pixels.size(); ++n) expect_rgba_eq(x.pixels[n], y.pixels[n]);
}

}  // namespace
}  // namespace vpsim

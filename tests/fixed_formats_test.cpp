// Number formats (golden/arith/number_format.h): the quantizer against closed
// forms, their names, the frame-level closed form of a pixel format, and the
// hardware bit-exact against the golden in fixed formats for every mode.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "golden/arith/number_format.h"
#include "golden/frame/frame.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"
#include "hwmodel/config_error.h"
#include "hwmodel/hw_config.h"
#include "tests/hw_check.h"
#include "traces/images/image_quality.h"

namespace vpsim {
namespace {

using arith::NumberFormat;
using arith::Rounding;

NumberFormat fmt(const std::string& name, Rounding r = Rounding::NearestEven, bool saturate = true) {
  NumberFormat f;
  f.rounding = r;
  f.saturate = saturate;
  EXPECT_TRUE(arith::parse_number_format(name, f)) << name;
  return f;
}

TEST(NumberFormat, NearestEvenTiesAndSteps) {
  const NumberFormat q0 = fmt("uq4.0"), q2 = fmt("uq4.2");
  EXPECT_EQ(q0.quantize(0.5f), 0.0f);
  EXPECT_EQ(q0.quantize(1.5f), 2.0f);
  EXPECT_EQ(q0.quantize(2.5f), 2.0f);
  EXPECT_EQ(q0.quantize(2.5000002f), 3.0f);
  EXPECT_EQ(q2.quantize(0.125f), 0.0f);   // the tie between 0 and 0.25 goes to the even code 0
  EXPECT_EQ(q2.quantize(0.375f), 0.5f);   // between 0.25 (1) and 0.5 (2): to 2
  EXPECT_EQ(q2.quantize(3.3f), 3.25f);
  EXPECT_EQ(q2.width(), 6);
}

TEST(NumberFormat, TruncateDropsTheLowBitsTowardMinusInfinity) {
  const NumberFormat u = fmt("uq4.2", Rounding::Truncate), s = fmt("sq3.1", Rounding::Truncate);
  EXPECT_EQ(u.quantize(3.49f), 3.25f);
  EXPECT_EQ(u.quantize(0.2499f), 0.0f);
  EXPECT_EQ(s.quantize(-0.3f), -0.5f);
  EXPECT_EQ(s.quantize(-1.0f), -1.0f);
  EXPECT_EQ(s.quantize(1.99f), 1.5f);
  EXPECT_EQ(s.width(), 5);
}

TEST(NumberFormat, SaturateOrWrap) {
  const NumberFormat sat = fmt("uq1.2"), wrap = fmt("uq2.0", Rounding::NearestEven, false);
  EXPECT_EQ(sat.quantize(5.0f), 1.75f);
  EXPECT_EQ(sat.quantize(-3.0f), 0.0f);
  EXPECT_EQ(sat.quantize(INFINITY), 1.75f);
  EXPECT_EQ(fmt("sq2.1").quantize(-10.0f), -4.0f);
  EXPECT_EQ(fmt("sq2.1").quantize(10.0f), 3.5f);
  EXPECT_EQ(wrap.quantize(5.0f), 1.0f);  // 5 mod 4
  EXPECT_EQ(wrap.quantize(-1.0f), 3.0f);
  EXPECT_EQ(fmt("sq1.0", Rounding::NearestEven, false).quantize(2.0f), -2.0f);  // two's complement wrap
  EXPECT_EQ(fmt("sq1.0", Rounding::NearestEven, false).quantize(-3.0f), 1.0f);
  EXPECT_EQ(sat.quantize(NAN), 0.0f);
}

TEST(NumberFormat, UnormHoldsZeroAndOneExactly) {
  const NumberFormat u8 = fmt("unorm8"), u12 = fmt("unorm12");
  EXPECT_EQ(u8.quantize(0.0f), 0.0f);
  EXPECT_EQ(u8.quantize(1.0f), 1.0f);
  // A code is n/(2^b − 1) divided in binary32 (correctly rounded).
  EXPECT_EQ(u8.quantize(0.5f), 128.0f / 255.0f);  // 127.5 ties to the even 128
  EXPECT_EQ(u8.quantize(0.25f), 64.0f / 255.0f);  // 63.75
  EXPECT_EQ(u8.quantize(-0.1f), 0.0f);
  EXPECT_EQ(u8.quantize(7.0f), 1.0f);
  EXPECT_EQ(u12.quantize(0.5f), 2048.0f / 4095.0f);
  // Every code is a fixed point of the quantizer, truncating too (a code
  // rounded to binary32 may lie just below n/255): quantizing twice is once.
  const NumberFormat t8 = fmt("unorm8", Rounding::Truncate), t9 = fmt("unorm9", Rounding::Truncate);
  for (int n = 0; n <= 511; ++n) {
    if (n <= 255) {
      const float v = float(n) / 255.0f;
      EXPECT_EQ(u8.quantize(v), v) << n;
      EXPECT_EQ(t8.quantize(v), v) << n;
    }
    const float w = float(n) / 511.0f;
    EXPECT_EQ(t9.quantize(w), w) << n;
    EXPECT_EQ(t9.quantize(std::nextafter(w, 2.0f)), w) << n;
  }
  EXPECT_EQ(t8.quantize(0.999f), 254.0f / 255.0f);
}

TEST(NumberFormat, EveryCodeOfAFixedFormatIsExact) {
  for (const char* name : {"uq12.4", "sq11.12", "uq0.16", "uq24.0", "sq23.0"}) {
    const NumberFormat f = fmt(name);
    const double step = std::ldexp(1.0, -f.frac_bits);
    for (double v : {f.min_value(), f.max_value(), f.min_value() + step, f.max_value() - step, 0.0}) {
      EXPECT_EQ(double(f.quantize(float(v))), v) << name << " " << v;
      EXPECT_EQ(double(float(v)), v) << name << ": its codes are binary32 values";
    }
  }
}

TEST(NumberFormat, Binary32IsTheIdentityBitForBit) {
  const NumberFormat b;
  for (float x : {0.0f, -0.0f, 1e-40f, 3.14159f, -7e30f, INFINITY})
    EXPECT_EQ(std::bit_cast<uint32_t>(b.quantize(x)), std::bit_cast<uint32_t>(x));
  EXPECT_TRUE(std::isnan(b.quantize(NAN)));
  EXPECT_TRUE(arith::Formats{}.all_binary32());
}

TEST(NumberFormat, NamesRoundTripAndBadNamesAreRefused) {
  for (const char* name : {"binary32", "uq12.4", "sq3.12", "unorm8", "uq0.1", "unorm24", "sq0.23"}) {
    NumberFormat f;
    ASSERT_TRUE(arith::parse_number_format(name, f)) << name;
    EXPECT_EQ(arith::format_name(f), name);
  }
  for (const char* bad : {"", "float", "uq0.0", "uq20.5", "sq12.12", "unorm0", "unorm25", "uq1.", "uq.3", "q1.2",
                          "uq-1.2", "uq1.2x", "unorm8 ", "uq100.1"}) {
    NumberFormat f = fmt("uq4.4");
    EXPECT_FALSE(arith::parse_number_format(bad, f)) << bad;
    EXPECT_EQ(arith::format_name(f), "uq4.4") << "a refused name leaves the format as it was";
  }
}

TEST(NumberFormat, ConfigKeysAreStrictAndNameTheKey) {
  const hw::HwConfig c = hw::parse_hw_config(
      "[formats.sample]\nformat = \"uq12.4\"\nrounding = \"truncate\"\nsaturate = false\n", "t.toml");
  EXPECT_EQ(arith::format_name(c.formats.sample), "uq12.4");
  EXPECT_EQ(c.formats.sample.rounding, Rounding::Truncate);
  EXPECT_FALSE(c.formats.sample.saturate);
  EXPECT_EQ(hw::parse_hw_config(hw::hw_config_to_toml(c), "again").formats, c.formats);
  auto error_of = [](const std::vector<std::string>& overrides) {
    try {
      hw::load_hw_config("vp500", overrides);
    } catch (const hw::ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  for (const auto& [override, key] : std::vector<std::pair<std::string, std::string>>{
           {"formats.sample.format=\"uq12\"", "formats.sample.format"},
           {"formats.sample.format=12", "formats.sample.format"},
           {"formats.pixel.rounding=\"up\"", "formats.pixel.rounding"},
           {"formats.pixel.format=\"uq0.8\"", "formats.pixel.format"},  // cannot hold 1.0
           {"formats.gradient.format=\"uq8.4\"", "formats.gradient.format"},  // unsigned
           {"formats.weight.format=\"uq4.0\"", "formats.weight.format"},  // no fraction bits
           {"formats.samples.format=\"uq12.4\"", "formats.samples"}}) {
    const std::string e = error_of({override});
    EXPECT_NE(e.find(key), std::string::npos) << override << ": " << e;
  }
}

// A pixel format alone is the last step of every ray: the base plane is the
// binary32 one with each channel quantized, exactly.
TEST(FixedFrame, APixelFormatQuantizesTheBinary32BasePlane) {
  const Volume vol = load_volume("builtin:marschner-lobb?dims=20x17x15&bits=12");
  for (const char* mode : {"front-to-back", "mip"}) {
    const Scene s = default_scene({std::string("compositing.mode=\"") + mode + "\"", "view.width=40", "view.height=40"});
    arith::Formats formats;
    formats.pixel = fmt("unorm8");
    const Image exact = render_golden(make_frame(s, vol), vol, 1).base_plane;
    const Image fixed = render_golden(make_frame(s, vol, formats), vol, 1).base_plane;
    ASSERT_EQ(exact.pixels.size(), fixed.pixels.size());
    size_t changed = 0;
    for (size_t k = 0; k < exact.pixels.size(); ++k) {
      const arith::Rgba& e = exact.pixels[k];
      const arith::Rgba want{formats.pixel.quantize(e.r), formats.pixel.quantize(e.g), formats.pixel.quantize(e.b),
                             formats.pixel.quantize(e.a)};
      ASSERT_EQ(std::memcmp(&want, &fixed.pixels[k], sizeof want), 0) << mode << " pixel " << k;
      changed += std::memcmp(&e, &fixed.pixels[k], sizeof e) != 0;
    }
    EXPECT_GT(changed, exact.pixels.size() / 10) << "the format changed the picture";
  }
}

// A weight format with as many fraction bits as the weights have changes no bit.
TEST(FixedFrame, WeightsOfSixteenFractionBitsAreTheBinary32Ones) {
  const Volume vol = load_volume("builtin:marschner-lobb?dims=20x17x15&bits=12");
  const Scene s = default_scene({"view.direction=[0.3,-0.5,-1.0]", "view.width=40", "view.height=40"});
  arith::Formats formats;
  formats.weight = fmt("uq0.16");
  const Image a = render_golden(make_frame(s, vol), vol, 1).base_plane;
  const Image b = render_golden(make_frame(s, vol, formats), vol, 1).base_plane;
  EXPECT_EQ(diff(a, b), "bit-exact");
  formats.weight = fmt("uq0.4");
  EXPECT_NE(diff(a, render_golden(make_frame(s, vol, formats), vol, 1).base_plane), "bit-exact");
}

TEST(ImageQuality, ClosedForms) {
  Image a(2, 2), b(2, 2);
  for (auto& p : a.pixels) p = {0.25f, 0.5f, 0.75f, 1.0f};
  b = a;
  const ImageQuality same = image_quality(a, b);
  EXPECT_TRUE(std::isinf(same.psnr_db));
  EXPECT_EQ(same.max_error_steps, 0.0);
  EXPECT_EQ(same.beyond_one_step, 0.0);
  b.pixels[3].g += 2.0f / 255.0f;  // one channel of one pixel two steps off
  b.pixels[1].r -= 0.5f / 255.0f;  // one half a step off
  const ImageQuality q = image_quality(b, a);
  EXPECT_NEAR(q.max_error_steps, 2.0, 1e-4);
  EXPECT_NEAR(q.mean_error_steps, 2.5 / 16.0, 1e-5);
  EXPECT_EQ(q.beyond_one_step, 0.25);
  const double e2 = std::pow(2.0 / 255.0, 2) + std::pow(0.5 / 255.0, 2);
  EXPECT_NEAR(q.psnr_db, 10.0 * std::log10(16.0 / e2), 1e-3);
  // Values beyond [0, 1] count as a display shows them: clamped.
  Image c = a;
  c.pixels[0].a = 1.5f;  // shown as 1.0, as a's 1.0
  c.pixels[0].r = -0.2f;  // shown as 0, a's 0.25: 63.75 steps
  const ImageQuality clamped = image_quality(c, a);
  EXPECT_NEAR(clamped.max_error_steps, 63.75, 1e-4);
  EXPECT_EQ(clamped.beyond_one_step, 0.25);
}

// MIP of a constant volume: every ray that meets the volume shows c/max, so
// a pixel format's error is |round(255·c/max)/255 − c/max| exactly.
TEST(ImageQuality, ConstantVolumeUnderAPixelFormatHasItsKnownError) {
  const Volume vol = load_volume("builtin:constant?dims=9x8x7&bits=12&value=1000");
  const Scene s = default_scene({"compositing.mode=\"mip\"", "view.width=24", "view.height=24"});
  arith::Formats formats;
  formats.pixel = fmt("unorm8");
  const FrameSetup exact = make_frame(s, vol), fixed = make_frame(s, vol, formats);
  const Image a = render_golden(exact, vol, 1).base_plane, b = render_golden(fixed, vol, 1).base_plane;
  const double x = double(float(1000.0f) * (1.0f / 4095.0f));
  const double want = std::fabs(std::nearbyint(x * 255.0) / 255.0 - x) * 255.0;
  const ImageQuality q = image_quality(b, a);
  EXPECT_NEAR(q.max_error_steps, want, 1e-4);
  EXPECT_EQ(q.beyond_one_step, 0.0);
  size_t hit = 0;
  for (const arith::Rgba& p : a.pixels) hit += p.a == 1.0f;
  EXPECT_NEAR(q.mean_error_steps, want * 3.0 * double(hit) / (4.0 * double(a.pixels.size())), 1e-4);
}

// The narrow datapath of the study's candidates, and random formats.
hw::HwConfig fixed_hw(int pipelines) {
  hw::HwConfig h = ideal(pipelines);
  arith::Formats& f = h.formats;
  f.weight = fmt("uq0.8");
  f.sample = fmt("uq12.4");
  f.gradient = fmt("sq11.6", Rounding::Truncate);
  f.table_rgb = fmt("unorm8");
  f.table_alpha = fmt("unorm12");
  f.accumulator_rgb = fmt("uq1.11");
  f.accumulator_alpha = fmt("uq1.11", Rounding::Truncate);
  f.pixel = fmt("unorm8");
  return h;
}

hw::HwConfig random_formats(std::mt19937& rng, int pipelines) {
  hw::HwConfig h = ideal(pipelines);
  auto pick = [&](std::vector<const char*> names) {
    NumberFormat f;
    f.rounding = rng() % 2 ? Rounding::Truncate : Rounding::NearestEven;
    f.saturate = rng() % 4 != 0;
    EXPECT_TRUE(arith::parse_number_format(names[rng() % names.size()], f));
    return f;
  };
  arith::Formats& f = h.formats;
  f.weight = pick({"binary32", "uq0.2", "uq0.5", "uq0.10", "unorm6"});
  f.sample = pick({"binary32", "uq12.0", "uq12.3", "uq13.8"});
  f.gradient = pick({"binary32", "sq12.0", "sq11.5", "sq12.10"});
  f.table_rgb = pick({"binary32", "unorm4", "unorm8", "uq1.9"});
  f.table_alpha = pick({"binary32", "unorm6", "unorm12", "uq1.13"});
  f.accumulator_rgb = pick({"binary32", "uq1.7", "uq1.12", "unorm10"});
  f.accumulator_alpha = pick({"binary32", "uq1.6", "uq1.15", "unorm9"});
  f.pixel = pick({"binary32", "unorm8", "uq1.8", "unorm16"});
  // Wrapping sums are allowed only where no value leaves the range.
  for (NumberFormat* q : {&f.table_rgb, &f.table_alpha, &f.accumulator_rgb, &f.accumulator_alpha, &f.pixel})
    q->saturate = true;
  return h;
}

TEST(FixedHw, BitExactInFixedFormatsForEveryMode) {
  std::mt19937 rng(17);
  int n = 0;
  for (const auto& o : kModeOptions) {
    std::vector<std::string> scene = o;
    scene.push_back(random_direction(rng));
    scene.push_back("view.width=40");
    scene.push_back("view.height=40");
    const int p = 1 << (n++ % 5);
    SCOPED_TRACE(scene.front() + ", P = " + std::to_string(p));
    check({"builtin:marschner-lobb?dims=19x17x15&bits=12", scene, fixed_hw(p)});
  }
}

TEST(FixedHw, BitExactWithCropClipSectionsAndStalls) {
  std::mt19937 rng(5);
  hw::HwConfig h = fixed_hw(4);
  h.memory.ideal = false;
  h.section_width = 7;
  h.stall_rate = 0.05;
  check({"builtin:shepp-logan?dims=25x21x23&bits=12",
         {random_direction(rng), "view.width=40", "view.height=40", "crop.enabled=true", "crop.preset=\"cross\"",
          "crop.x=[5,18]", "crop.y=[4,15]", "crop.z=[6,16]"},
         h});
  check({"builtin:shepp-logan?dims=25x21x23&bits=12",
         {random_direction(rng), "view.width=40", "view.height=40",
          "clip=[{normal=[1.0,0.5,0.2],distance=-2.0,thickness=6.0,falloff=2.0}]"},
         h});
}

// On-chip storage follows the widths: the ray state, the links and the beam
// FIFOs shrink with narrower formats, by the formulas of docs/architecture.md.
TEST(FixedHw, StorageFollowsTheFormats) {
  hw::HwConfig wide = ideal(4), narrow = ideal(4);
  narrow.formats.sample = fmt("uq12.4");
  narrow.formats.gradient = fmt("sq11.6");
  narrow.formats.accumulator_rgb = fmt("uq1.7");
  narrow.formats.accumulator_alpha = fmt("uq1.11");
  narrow.formats.table_rgb = fmt("unorm8");
  narrow.formats.table_alpha = fmt("unorm12");
  const Case c{"builtin:marschner-lobb?dims=19x17x15&bits=12", {"view.width=40", "view.height=40"}, wide};
  const hw::ChipResult a = check(c);
  const hw::ChipResult b = check({c.volume, c.scene, narrow});
  const double entries = stat(a, "compositor.ray_states.storage_bits") / 160.0;
  EXPECT_EQ(stat(b, "compositor.ray_states.storage_bits"), entries * (3 * 8 + 12 + 16));
  const double colour = 3 * 8 + 12;
  EXPECT_EQ(stat(b, "link.samples.storage_bits"), stat(b, "link.samples.capacity") * 4 * (16 + 18 + colour));
  EXPECT_EQ(stat(b, "link.gradients.storage_bits"), stat(b, "link.gradients.capacity") * 4 * (16 + 3 * 18 + colour));
  EXPECT_EQ(stat(b, "link.shaded.storage_bits"), stat(b, "link.shaded.capacity") * 4 * (16 + 32 + 3 * 18 + colour));
  EXPECT_EQ(stat(b, "gradient.beam_fifo1.storage_bits"), stat(b, "gradient.beam_fifo1.capacity") * 4 * (16 + 18));
  EXPECT_LT(b.sram_bits, a.sram_bits);
  EXPECT_EQ(a.cycles, b.cycles) << "without sectioning the formats change no cycle";
}

TEST(FixedHw, BitExactInRandomFormats) {
  std::mt19937 rng(23);
  for (int n = 0; n < 12; ++n) {
    const hw::HwConfig h = random_formats(rng, 1 << (n % 5));
    std::vector<std::string> scene = kModeOptions[size_t(n) % kModeOptions.size()];
    scene.push_back(random_direction(rng));
    scene.push_back("view.width=32");
    scene.push_back("view.height=32");
    std::string options;
    for (const std::string& o : scene) options += " -p '" + o + "'";
    SCOPED_TRACE("P = " + std::to_string(h.pipelines) + options + "\n" + hw::hw_config_to_toml(h));
    check({"builtin:marschner-lobb?dims=15x13x11&bits=12", scene, h});
  }
}

}  // namespace
}  // namespace vpsim

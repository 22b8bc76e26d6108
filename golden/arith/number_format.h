// The number formats of the datapath (docs/numerics.md, "Number formats"):
// what each stage's quantities are rounded to, shared by the golden and the
// hardware model so both quantize the same value at the same point.
//
// A fixed-point value travels as the binary32 float that equals it exactly:
// n·2^-F with |n| < 2^24 is a float, so a format is at most 24 bits wide.
// The arithmetic between two quantization points stays binary32; with inputs
// that narrow, a lerp or a product of two such values is exact in binary32
// whenever its exact result fits 24 bits, and the quantization after it is
// then the fixed-point datapath's own rounding.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <string>

namespace vpsim::arith {

enum class Rounding : uint8_t { NearestEven, Truncate };  // truncate: toward −∞ (drop the low bits)

struct NumberFormat {
  enum class Kind : uint8_t {
    Binary32,  // no quantization (the default)
    Fixed,     // n·2^-frac_bits; n in [−2^(I+F), 2^(I+F) − 1] signed, [0, 2^(I+F) − 1] unsigned
    Unorm,     // n/(2^bits − 1), n in [0, 2^bits − 1]: 0 and 1 exact (an 8-bit channel)
  };
  Kind kind = Kind::Binary32;
  bool is_signed = false;
  int int_bits = 0, frac_bits = 0;  // Fixed
  int bits = 0;                     // Unorm
  Rounding rounding = Rounding::NearestEven;
  bool saturate = true;  // else wrap around modulo the format's range, as plain adders do

  bool binary32() const { return kind == Kind::Binary32; }
  // Storage bits of one value.
  int width() const {
    switch (kind) {
      case Kind::Fixed: return int(is_signed) + int_bits + frac_bits;
      case Kind::Unorm: return bits;
      default: return 32;
    }
  }
  // The largest and smallest values it holds.
  double max_value() const {
    if (kind == Kind::Fixed) return std::ldexp(std::ldexp(1.0, int_bits + frac_bits) - 1.0, -frac_bits);
    return kind == Kind::Unorm ? 1.0 : 3.4028234663852886e38;
  }
  double min_value() const {
    if (kind == Kind::Fixed) return is_signed ? -std::ldexp(1.0, int_bits) : 0.0;
    return kind == Kind::Unorm ? 0.0 : -3.4028234663852886e38;
  }
  bool operator==(const NumberFormat&) const = default;

  // Works out the quantizer's constants from kind, is_signed and the bit
  // counts: parse_number_format calls it; call it after setting those by hand.
  void compile() {
    const bool fixed = kind == Kind::Fixed;
    const int magnitude = fixed ? int_bits + frac_bits : bits;
    hi_ = kind == Kind::Binary32 ? 0.0f : float((uint32_t(1) << magnitude) - 1u);
    lo_ = fixed && is_signed ? -float(uint32_t(1) << magnitude) : 0.0f;
    scale_ = fixed ? pow2(frac_bits) : kind == Kind::Unorm ? hi_ : 1.0f;
    inv_scale_ = fixed ? pow2(-frac_bits) : 1.0f;
  }

  // x in this format. NaN becomes 0 in a fixed format (no code means NaN).
  float quantize(float x) const {
    if (kind == Kind::Binary32) [[likely]]
      return x;
    return quantize_fixed(x);
  }

 private:
  // All in binary32, inline: x·2^F is exact (a power of two), rounding to an
  // integer is one add and one subtract of 2^23 (exact below 2^23, and every
  // float above is an integer already), and the code back is one product or
  // one correctly rounded division.
  static float pow2(int e) { return std::bit_cast<float>(uint32_t(127 + e) << 23); }
  // The codes' range and the scale to them, from the shape (compile()).
  float scale_ = 1, inv_scale_ = 1, lo_ = 0, hi_ = 0;
  static float round_even(float s) {
    const float m = std::copysign(8388608.0f, s);  // 2^23
    return std::fabs(s) < 8388608.0f ? (s + m) - m : s;
  }
  [[gnu::always_inline]] float quantize_fixed(float x) const {
    const float s = x * scale_;
    float n = round_even(s);
    if (rounding == Rounding::Truncate) {
      if (n > s) n -= 1.0f;
      // A unorm code n/(2^b − 1) is rounded to binary32, possibly just below
      // the code: truncating it again must give the code back (quantizing
      // twice is quantizing once, so a skipped identity step changes no bit).
      if (kind == Kind::Unorm && n < hi_ && (n + 1.0f) / hi_ <= x) n += 1.0f;
    }
    if (!(n >= lo_ && n <= hi_)) [[unlikely]]  // out of range, or NaN
      n = out_of_range(n);
    return kind == Kind::Fixed ? n * inv_scale_ : n / hi_;
  }
  [[gnu::cold, gnu::noinline]] float out_of_range(float n) const {
    if (std::isnan(n)) return 0.0f;
    return saturate || std::isinf(n) ? (n < lo_ ? lo_ : hi_) : wrap(n, lo_, hi_);
  }
  // n modulo the 2^w codes of [lo, hi], as a plain adder wraps (cold: only
  // without saturation, for values out of range).
  [[gnu::cold]] static float wrap(float n, float lo, float hi) {
    const double span = double(hi) - double(lo) + 1.0;
    return float(double(lo) + std::fmod(std::fmod(double(n) - double(lo), span) + span, span));
  }
};

// The formats of one datapath: the quantities each stage rounds, in data-flow
// order. The default is binary32 everywhere, the float datapath bit for bit.
struct Formats {
  NumberFormat weight;          // interpolation weights: the sample position's fraction
  NumberFormat sample;          // the interpolated sample value, in voxel units
  NumberFormat gradient;        // each physical gradient component
  NumberFormat table_rgb;       // classification-table (and preintegration-table) R, G, B
  NumberFormat table_alpha;     //   and α entries (associated colour)
  NumberFormat accumulator_rgb;    // the ray state's colour
  NumberFormat accumulator_alpha;  //   and opacity, after every compositing step
  NumberFormat pixel;           // the base-plane pixel, every channel
  bool all_binary32() const {
    return weight.binary32() && sample.binary32() && gradient.binary32() && table_rgb.binary32() &&
           table_alpha.binary32() && accumulator_rgb.binary32() && accumulator_alpha.binary32() && pixel.binary32();
  }
  bool operator==(const Formats&) const = default;
};

// Every quantity of a Formats by its name ("sample"): the one list the
// hardware config's keys ("formats.sample.format"), checks and costs go through.
template <class Fs, class F>  // Fs: Formats or const Formats
void for_each_format(Fs& formats, F&& f) {
  f("weight", formats.weight);
  f("sample", formats.sample);
  f("gradient", formats.gradient);
  f("table_rgb", formats.table_rgb);
  f("table_alpha", formats.table_alpha);
  f("accumulator_rgb", formats.accumulator_rgb);
  f("accumulator_alpha", formats.accumulator_alpha);
  f("pixel", formats.pixel);
}

// "binary32", "uq12.4" / "sq3.12" (unsigned / signed fixed point, integer and
// fraction bits), "unorm8"; the text parse_number_format reads.
std::string format_name(const NumberFormat& f);
// The format part of a name (rounding and saturation are left as they are in
// `into`); false if `name` is none of the forms above or a width is out of
// range (fixed: 1 to 24 bits in all; unorm: 1 to 24).
bool parse_number_format(const std::string& name, NumberFormat& into);

}  // namespace vpsim::arith

#include "golden/arith/number_format.h"

#include <charconv>

namespace vpsim::arith {

namespace {

// A decimal in [0, 99] at s[pos...], advancing pos.
bool number_at(const std::string& s, size_t& pos, int& out) {
  const char* first = s.data() + pos;
  const char* last = s.data() + s.size();
  const auto [end, ec] = std::from_chars(first, last, out);
  if (ec != std::errc() || end == first || end - first > 2 || out < 0) return false;
  pos = size_t(end - s.data());
  return true;
}

}  // namespace

std::string format_name(const NumberFormat& f) {
  switch (f.kind) {
    case NumberFormat::Kind::Fixed:
      return std::string(f.is_signed ? "sq" : "uq") + std::to_string(f.int_bits) + "." + std::to_string(f.frac_bits);
    case NumberFormat::Kind::Unorm: return "unorm" + std::to_string(f.bits);
    default: return "binary32";
  }
}

bool parse_number_format(const std::string& name, NumberFormat& into) {
  NumberFormat f = into;
  if (name == "binary32") {
    f.kind = NumberFormat::Kind::Binary32;
  } else if (name.rfind("unorm", 0) == 0) {
    size_t pos = 5;
    if (!number_at(name, pos, f.bits) || pos != name.size() || f.bits < 1 || f.bits > 24) return false;
    f.kind = NumberFormat::Kind::Unorm;
  } else if (name.size() > 2 && (name[0] == 'u' || name[0] == 's') && name[1] == 'q') {
    size_t pos = 2;
    if (!number_at(name, pos, f.int_bits) || pos >= name.size() || name[pos] != '.') return false;
    ++pos;
    if (!number_at(name, pos, f.frac_bits) || pos != name.size()) return false;
    f.kind = NumberFormat::Kind::Fixed;
    f.is_signed = name[0] == 's';
    if (f.width() < 1 || f.width() > 24) return false;
  } else {
    return false;
  }
  f.compile();
  into = f;
  return true;
}

}  // namespace vpsim::arith

// Text that toml++ 3.3.0 may see: golden/input/toml_text.h.
#include "golden/input/toml_text.h"

#include <charconv>
#include <cstdint>
#include <cstdio>

#include "golden/input/quote.h"

namespace vpsim {
namespace {

// The length of the UTF-8 sequence at s[i] and its code point; 0 if it is
// not valid (strictly: no overlong form, no surrogate, at most U+10FFFF).
size_t utf8_at(std::string_view s, size_t i, uint32_t& cp) { return detail::utf8_length(s, i, cp); }

}  // namespace

std::string override_label(std::string_view text) { return "override \"" + quote_input(text) + "\""; }

std::string number_out_of_range(std::string_view raw) {
  std::string digits;  // without TOML's '_' separators and a leading '+'
  for (char c : raw)
    if (c != '_') digits += c;
  if (!digits.empty() && digits[0] == '+') digits.erase(0, 1);
  if (digits.empty() || digits.size() > 4096) return "";
  const char* first = digits.data();
  const char* last = first + digits.size();
  const bool integer = digits.find_first_of(".eE") == std::string::npos;
  if (integer) {
    int64_t v = 0;
    const auto [end, ec] = std::from_chars(first, last, v);
    if (ec == std::errc::result_out_of_range && end == last)
      return quote_input(raw) + " is out of range for an integer (-9223372036854775808 .. 9223372036854775807)";
    return "";
  }
  double v = 0;
  const auto [end, ec] = std::from_chars(first, last, v);
  if (ec == std::errc::result_out_of_range && end == last)
    return quote_input(raw) + " is out of range for a float (64-bit: magnitudes up to about 1.8e308, down to 2.2e-308)";
  return "";
}

bool valid_utf8(std::string_view s) {
  uint32_t cp = 0;
  for (size_t i = 0, n = 0; i < s.size(); i += n)
    if ((n = utf8_at(s, i, cp)) == 0) return false;
  return true;
}

std::string toml_safe_text(std::string_view s) {
  enum class In { Normal, Comment, Basic, Literal, MlBasic, MlLiteral } in = In::Normal;
  std::string out;
  out.reserve(s.size());
  size_t i = 0, line = 1, line_start = 0;
  bool trimming = false;  // in the whitespace after a line-ending backslash
  // Where a quote opens a string. toml++ reads a bare value (a number, date,
  // boolean) up to a character that ends values, asking of each whether it
  // is whitespace: in "x = 0.9'9\u00D7" the quote is part of the value, not
  // the start of a string, and toml++ asks about the U+00D7 (found by
  // fuzz_hw_config). So a quote opens a string only where a key or a value
  // may start: after whitespace, '=', '[', '{' or ',', or after a '.' on the
  // key side of a statement (a dotted key, a.'b'); anywhere else (after a
  // bare character, a closing bracket or quote: never valid TOML) it is an
  // ordinary character, and what follows it is checked as text outside
  // strings. `prev` is the last character outside strings and comments (a
  // string's closing quote counts), `value_side` whether a '=' came since
  // the statement began, `open` the arrays and inline tables open on the
  // value side (they may span lines; keys follow '{' and ',' in a table).
  char prev = '\n';
  bool value_side = false;
  std::string open;
  auto opens_string = [&] {
    return prev == ' ' || prev == '\t' || prev == '\r' || prev == '\n' || prev == '=' || prev == '[' ||
           prev == '{' || prev == ',' || (prev == '.' && !value_side);
  };
  auto track = [&](char c) {
    const bool in_table = !open.empty() && open.back() == '{';
    if (c == '=' && (open.empty() || in_table)) value_side = true;
    else if (c == '[' && value_side) open.push_back('[');
    else if (c == '{' && value_side) open.push_back('{'), value_side = false;
    else if (c == ',' && in_table) value_side = false;
    else if (c == ']' && !open.empty() && open.back() == '[') open.pop_back();
    else if (c == '}' && in_table) open.pop_back(), value_side = true;
  };
  auto fail = [&](size_t at, const std::string& what) {
    size_t column = 1;
    for (size_t k = line_start; k < at; ++k) column += (static_cast<unsigned char>(s[k]) & 0xC0) != 0x80;
    throw TomlTextError{line, column, what};
  };
  auto run = [&](char q) {  // quotes in a row from i
    size_t k = i;
    while (k < s.size() && s[k] == q) ++k;
    return k - i;
  };
  auto copy = [&](size_t n) {
    out.append(s.substr(i, n));
    i += n;
  };
  if (s.substr(0, 3) == "\xEF\xBB\xBF") copy(3);  // a byte-order mark, which toml++ skips
  while (i < s.size()) {
    const char c = s[i];
    const bool ascii = static_cast<unsigned char>(c) < 0x80;
    if (c == '\n') {
      copy(1);
      ++line;
      line_start = i;
      if (in == In::Comment || in == In::Basic || in == In::Literal) in = In::Normal;
      if (in == In::Normal) {
        prev = '\n';
        if (open.empty()) value_side = false;
      }
      continue;
    }
    switch (in) {
      case In::Normal:
        if (!ascii) fail(i, "non-ASCII character outside a string or comment");
        if (c == '#') {
          in = In::Comment;
        } else if ((c == '"' || c == '\'') && opens_string()) {
          const bool ml = run(c) >= 3;
          in = c == '"' ? (ml ? In::MlBasic : In::Basic) : (ml ? In::MlLiteral : In::Literal);
          copy(ml ? 3 : 1);
          continue;
        } else {
          track(c);
          prev = c;
        }
        break;
      case In::Comment:
        break;
      case In::Basic:
        if (c == '\\' && i + 1 < s.size() && s[i + 1] != '\n') {
          copy(2);
          continue;
        }
        if (c == '"') in = In::Normal, prev = c;
        break;
      case In::Literal:
        if (c == '\'') in = In::Normal, prev = c;
        break;
      case In::MlLiteral:
        if (c == '\'' && run(c) >= 3) {
          copy(run(c));
          in = In::Normal;
          prev = c;
          continue;
        }
        break;
      case In::MlBasic:
        if (trimming && (c == ' ' || c == '\t' || c == '\r')) break;
        if (trimming && !ascii) {
          uint32_t cp = 0;
          const size_t n = utf8_at(s, i, cp);
          if (n == 0) fail(i, "invalid UTF-8");
          char esc[16];
          std::snprintf(esc, sizeof esc, cp > 0xFFFF ? "\\U%08X" : "\\u%04X", unsigned(cp));
          out += esc;
          i += n;
          trimming = false;
          continue;
        }
        trimming = false;
        if (c == '\\' && i + 1 < s.size()) {
          const char d = s[i + 1];
          if (static_cast<unsigned char>(d) >= 0x80)
            fail(i, "invalid escape sequence: a backslash before a non-ASCII character");
          if (d == ' ' || d == '\t' || d == '\r' || d == '\n') {
            trimming = true;
            copy(1);
          } else {
            copy(2);
          }
          continue;
        }
        if (c == '"' && run(c) >= 3) {
          copy(run(c));
          in = In::Normal;
          prev = c;
          continue;
        }
        break;
    }
    copy(1);
  }
  return out;
}

}  // namespace vpsim

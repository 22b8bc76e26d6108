// Text that toml++ may see. toml++ 3.3.0 (Debian 12's) decides whether a
// non-ASCII code point is whitespace through a lookup that reaches
// TOML_UNREACHABLE (__builtin_unreachable) for most code points below U+0500
// and some others: undefined behaviour (upstream marzer/tomlplusplus#190 and
// #295). Found by fuzzing (docs/reliability.md "Fuzzing"). It asks only
// outside strings and comments, after a backslash in a multi-line basic
// string, and for the first characters after a line-ending backslash there.
// So every TOML text vpsim reads (scenes, hardware configs, their overrides)
// goes through toml_safe_text before toml++ sees it: a non-ASCII character
// outside strings and comments (never valid TOML) and a backslash before one
// in a """ string (an invalid escape) are syntax errors reported here, and a
// non-ASCII character that ends the whitespace after a line-ending backslash
// (valid TOML) is passed on as its \uXXXX escape, which denotes the same
// string.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vpsim {

// A syntax error found by toml_safe_text (1-based line, column in characters).
struct TomlTextError {
  size_t line = 0, column = 0;
  std::string what;
};

// `s`, made safe for toml++ as above; throws TomlTextError.
std::string toml_safe_text(std::string_view s);

// How a message names an override: override "KEY=VALUE", escaped and
// bounded (golden/input/quote.h).
std::string override_label(std::string_view text);

// Why `raw`, written as a TOML decimal integer or float, is no TOML number:
// "" if it is one or is no number at all. An override's value toml++ cannot
// parse is taken as a string; "1e309" or "18446744073709551615" are meant as
// numbers, and are errors ("out of range"), not strings.
std::string number_out_of_range(std::string_view raw);

// Strictly valid UTF-8: no overlong form, no surrogate, at most U+10FFFF.
bool valid_utf8(std::string_view s);

}  // namespace vpsim

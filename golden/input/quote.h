// How an error message may show a piece of its input (a file name, key,
// value, override, table token): escaped, so that no byte of a file or
// argument can drive the terminal (ESC, BEL, ...) or cut the message (NUL),
// and bounded, so that a 5 MB path or value is not echoed whole
// (docs/reliability.md "Error messages").
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace vpsim {

namespace detail {

// The length of the valid UTF-8 sequence at s[i] (strictly: no overlong
// form, no surrogate, at most U+10FFFF) and its code point; 0 if invalid.
inline size_t utf8_length(std::string_view s, size_t i, uint32_t& cp) {
  const unsigned char b = static_cast<unsigned char>(s[i]);
  const size_t n = b < 0x80 ? 1 : b >= 0xC2 && b <= 0xDF ? 2 : b >= 0xE0 && b <= 0xEF ? 3 : b >= 0xF0 && b <= 0xF4 ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  cp = n == 1 ? b : n == 2 ? b & 0x1Fu : n == 3 ? b & 0x0Fu : b & 0x07u;
  for (size_t k = 1; k < n; ++k) {
    const unsigned char t = static_cast<unsigned char>(s[i + k]);
    if ((t & 0xC0) != 0x80) return 0;
    cp = cp << 6 | (t & 0x3Fu);
  }
  static constexpr uint32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < kMin[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

inline void append_hex(std::string& out, const char* prefix, uint32_t v, int digits) {
  static constexpr char kHex[] = "0123456789abcdef";
  out += prefix;
  for (int d = digits - 1; d >= 0; --d) out += kHex[(v >> (4 * d)) & 0xF];
}

}  // namespace detail

// `s` with every control character (C0, DEL, C1) and every byte that is not
// valid UTF-8 written as an escape: \x1b, \x00, \u009b. With `spaces`, a
// newline, carriage return or tab becomes a space instead (for text that is
// ours or a library's, where a line break only has to go: the one-line rule).
inline std::string escape_controls(std::string_view s, bool spaces = false) {
  std::string out;
  out.reserve(s.size());
  for (size_t i = 0; i < s.size();) {
    uint32_t cp = 0;
    const size_t n = detail::utf8_length(s, i, cp);
    if (n == 0) {
      detail::append_hex(out, "\\x", static_cast<unsigned char>(s[i]), 2);
      ++i;
      continue;
    }
    if (spaces && (cp == '\n' || cp == '\r' || cp == '\t')) out += ' ';
    else if (cp < 0x20 || cp == 0x7F) detail::append_hex(out, "\\x", cp, 2);
    else if (cp >= 0x80 && cp <= 0x9F) detail::append_hex(out, "\\u", cp, 4);
    else out.append(s.substr(i, n));
    i += n;
  }
  return out;
}

// A piece of input as an error message may quote it: escaped as above, and
// if longer than 2 * keep + 16 characters, its first and last `keep` characters
// (never splitting an escape or a UTF-8 sequence) around "...(N bytes)...".
inline std::string quote_input(std::string_view s, size_t keep = 60) {
  const std::string e = escape_controls(s);  // valid UTF-8: characters start at non-continuation bytes
  auto starts_char = [&](size_t i) { return i >= e.size() || (static_cast<unsigned char>(e[i]) & 0xC0) != 0x80; };
  size_t chars = 0;
  for (size_t i = 0; i < e.size(); ++i) chars += starts_char(i);
  if (chars <= 2 * keep + 16) return e;
  auto offset_of = [&](size_t k) {  // the byte offset of character k
    size_t i = 0;
    for (size_t c = 0; i < e.size(); ++i)
      if (starts_char(i) && c++ == k) break;
    return i;
  };
  // Never cut an escape (\xNN, \uNNNN): move a cut inside one to its backslash.
  auto unsplit = [&](size_t at) {
    for (size_t b = at; b > 0 && at - b < 6; --b)
      if (e[b - 1] == '\\' && (e[b] == 'x' || e[b] == 'u') && b - 1 + (e[b] == 'x' ? 4 : 6) > at) return b - 1;
    return at;
  };
  return e.substr(0, unsplit(offset_of(keep))) + "...(" + std::to_string(s.size()) + " bytes)..." +
         e.substr(unsplit(offset_of(chars - keep)));
}

// A message from a library or a file header, as an error may include it:
// line breaks become spaces (it is prose, not a value), bounded likewise.
inline std::string quote_message(std::string_view s, size_t keep = 200) {
  return quote_input(escape_controls(s, true), keep);
}

}  // namespace vpsim

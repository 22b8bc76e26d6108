// NRRD (.nrrd, or .nhdr with detached data) through Teem. The header is read
// alone first (skipData) so dims, type and the memory limit are checked
// before Teem allocates anything.
#include <teem/nrrd.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>

#include "golden/input/stderr_capture.h"
#include "golden/volumes/volume_readers.h"

namespace vpsim::detail {
namespace {

struct NrrdFree {
  void operator()(Nrrd* n) const { nrrdNuke(n); }
};
struct NioFree {
  void operator()(NrrdIoState* n) const { nrrdIoStateNix(n); }
};
using NrrdPtr = std::unique_ptr<Nrrd, NrrdFree>;
using NioPtr = std::unique_ptr<NrrdIoState, NioFree>;

// Teem keeps errors in biff as a stack of lines, outermost first; we keep the
// innermost (the cause) and free the text as biff requires.
std::string biff_cause() {
  char* err = biffGetDone(NRRD);
  std::string text = err ? err : "";
  std::free(err);
  std::string cause;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (end > start) cause = text.substr(start, end - start);
    start = end + 1;
  }
  if (cause.rfind("[nrrd] ", 0) == 0) cause.erase(0, 7);
  return cause.empty() ? "unknown Teem error" : cause;
}

std::optional<SampleType> sample_type(int type) {
  switch (type) {
    case nrrdTypeUChar: return SampleType::u8;
    case nrrdTypeChar: return SampleType::i8;
    case nrrdTypeUShort: return SampleType::u16;
    case nrrdTypeShort: return SampleType::i16;
    case nrrdTypeUInt: return SampleType::u32;
    case nrrdTypeInt: return SampleType::i32;
    case nrrdTypeFloat: return SampleType::f32;
    case nrrdTypeDouble: return SampleType::f64;
    default: return std::nullopt;
  }
}

// Returns the dims after checking dimension, type, axis kinds and the limit.
std::array<int, 3> check_header(const std::string& spec, const Nrrd& n, uint64_t max_bytes) {
  if (n.dim != 3)
    fail_volume(spec, "NRRD has dimension " + std::to_string(n.dim) + "; only 3D scalar volumes are supported");
  if (!sample_type(n.type))
    fail_volume(spec, std::string("unsupported NRRD type ") + airEnumStr(nrrdType, n.type) +
                          " (supported: uint8 int8 uint16 int16 uint32 int32 float32 float64)");
  for (unsigned i = 0; i < 3; ++i) {
    int kind = n.axis[i].kind;
    // A colour or vector axis would be misread as a spatial one.
    if (kind != nrrdKindUnknown && !nrrdKindIsDomain(kind))
      fail_volume(spec, "NRRD axis " + std::to_string(i) + " is of kind '" + airEnumStr(nrrdKind, kind) +
                            "', not spatial; only scalar volumes are supported");
  }
  std::array<int64_t, 3> dims{};
  for (int i = 0; i < 3; ++i) dims[i] = int64_t(std::min<size_t>(n.axis[i].size, size_t(INT64_MAX)));
  return check_dims(spec, dims, max_bytes, unsigned(type_size(*sample_type(n.type))));
}

FileSpacing spacing_of(const Nrrd& n) {
  FileSpacing out;
  for (unsigned i = 0; i < 3; ++i) {
    double sp = 0.0, dir[NRRD_SPACE_DIM_MAX];
    int status = nrrdSpacingCalculate(&n, i, &sp, dir);
    // Scalar "spacings" or the norm of "space directions"; nothing if unset.
    if (status == nrrdSpacingStatusScalarNoSpace || status == nrrdSpacingStatusScalarWithSpace ||
        status == nrrdSpacingStatusDirection)
      out[i] = sp;
  }
  return out;
}

// ---- the header, checked before Teem sees it ------------------------------
// Teem 1.12 trusts the "data file" field of a NRRD header (attached .nrrd or
// detached .nhdr) and, even when only the header is read (skipData), opens
// the data files it names. Found while fuzzing (docs/reliability.md
// "Fuzzing"; each case is in tests/fuzz/regressions/fuzz_nrrd):
//  - the iterator form "data file: FMT MIN MAX STEP" passes FMT to sprintf
//    after checking only that its first conversion is %<digits>d: "%d%s"
//    crashes, "%99d" overflows Teem's 10-character heap buffer;
//  - its file count is a loop "for (i = MIN; i <= MAX; i += STEP)" on int:
//    MAX = 2147483647 never ends (and is signed overflow);
//  - "-" is standard input, and a FIFO, terminal or device blocks or never
//    ends.
// So every "data file" field must be one of: a plain file name; LIST (names
// on the following lines); or the iterator with a format whose only
// conversion is %d with an optional width of at most 10 ("%%" aside), at
// most kMaxDataFiles files and no int overflow. Each named file that exists
// must be a regular file. Teem reads any other file it can open, as the user
// running vpsim could; its content is only ever voxel data.

constexpr size_t kMaxHeaderBytes = size_t(1) << 20;
constexpr int64_t kMaxDataFiles = 65536;

// The header's lines after the magic (to the first empty line, or the whole
// file for a detached header), with "\r\n" endings undone. The first line
// must be the NRRD magic: nrrdLoad picks the format by content, and its
// other readers (PNM, PNG, VTK, plain text) are not what a .nrrd or .nhdr
// is; its text reader also leaks on bad input (found by fuzzing).
std::vector<std::string> header_lines(const std::string& spec, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string text;  // read in chunks up to the end of the header, at most the limit
  char chunk[4096];
  for (bool ended = false; !ended && in && text.size() <= kMaxHeaderBytes;) {
    const size_t from = text.size() < 2 ? 0 : text.size() - 2;
    in.read(chunk, sizeof chunk);
    text.append(chunk, size_t(in.gcount()));
    ended = text.find("\n\n", from) != std::string::npos || text.find("\n\r\n", from) != std::string::npos;
  }
  if (text.rfind("NRRD", 0) != 0)
    fail_volume(spec, "not a readable NRRD file: the first line is not a NRRD magic such as NRRD0004");
  std::vector<std::string> lines;
  size_t start = text.find('\n');
  while (start != std::string::npos && start + 1 < text.size()) {
    size_t end = text.find('\n', start + 1);
    if (end == std::string::npos && text.size() > kMaxHeaderBytes)
      fail_volume(spec, "NRRD header longer than " + std::to_string(kMaxHeaderBytes) + " bytes");
    std::string line = text.substr(start + 1, end == std::string::npos ? std::string::npos : end - start - 1);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) break;
    lines.push_back(std::move(line));
    start = end;
  }
  return lines;
}

// The value of a "data file:" (or "datafile:", any case) field; nullopt for
// other lines. Matched loosely (any spacing) so that nothing Teem would take
// as the field escapes the check.
std::optional<std::string> data_file_value(const std::string& line) {
  if (line.empty() || line[0] == '#') return std::nullopt;
  size_t colon = line.find(':');
  if (colon == std::string::npos) return std::nullopt;
  std::string key;
  for (char c : line.substr(0, colon))
    if (c != ' ' && c != '\t') key += char(std::tolower(static_cast<unsigned char>(c)));
  if (key != "datafile") return std::nullopt;
  size_t start = line.find_first_not_of(" \t", colon + 1);
  return start == std::string::npos ? std::string() : line.substr(start);
}

// A data file Teem will open must not be standard input or a non-regular
// file; one that does not exist is left for Teem to report.
void check_data_file(const std::string& spec, const std::string& header, const std::string& name) {
  if (name == "-") fail_volume(spec, "NRRD data file '-' (standard input) is not supported");
  std::filesystem::path p = name;
  if (name.empty() || name[0] != '/') p = std::filesystem::path(header).parent_path() / name;
  std::error_code ec;
  auto st = std::filesystem::status(p, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
    fail_volume(spec, "NRRD data file '" + name + "' is not a regular file");
}

// A 32-bit decimal integer, as all of the token.
bool int_token(const std::string& t, int64_t& out) {
  if (t.empty() || t.size() > 11) return false;
  size_t i = t[0] == '-' || t[0] == '+' ? 1 : 0;
  if (i == t.size() || !std::all_of(t.begin() + std::ptrdiff_t(i), t.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return false;
  out = std::stoll(t);
  return out >= INT32_MIN && out <= INT32_MAX;
}

// "FMT MIN MAX STEP [DIM]": checks it and each file it names.
void check_iterator(const std::string& spec, const std::string& header, const std::string& value) {
  auto bad = [&](const std::string& why) {
    fail_volume(spec, "NRRD data file '" + value + "': " + why);
  };
  std::vector<std::string> tok;
  for (size_t b = value.find_first_not_of(" \t"); b != std::string::npos; b = value.find_first_not_of(" \t", b)) {
    size_t e = value.find_first_of(" \t", b);
    tok.push_back(value.substr(b, e - b));
    b = e;
  }
  const std::string& fmt = tok.at(0);  // value contains '%', so there is a token
  std::string prefix, suffix;
  int conversions = 0, width = 0;
  bool zero_pad = false;
  for (size_t i = 0; i < fmt.size(); ++i) {
    std::string& out = conversions ? suffix : prefix;
    if (fmt[i] != '%') {
      out += fmt[i];
    } else if (i + 1 < fmt.size() && fmt[i + 1] == '%') {
      out += '%';
      ++i;
    } else {
      size_t d = i + 1;
      while (d < fmt.size() && d - i <= 3 && std::isdigit(static_cast<unsigned char>(fmt[d]))) ++d;
      if (d >= fmt.size() || fmt[d] != 'd' || d - i - 1 > 2)
        bad("a '%' in a data file name must be %% or the one %d (with a width of at most 10) of a "
            "\"FORMAT MIN MAX STEP\" list");
      zero_pad = d > i + 1 && fmt[i + 1] == '0';
      width = d > i + 1 ? std::stoi(fmt.substr(i + 1, d - i - 1)) : 0;
      if (width > 10) bad("%d width over 10");
      ++conversions;
      i = d;
    }
  }
  if (conversions != 1) bad("the format must have exactly one %d");
  int64_t lo = 0, hi = 0, step = 0;
  if (tok.size() < 4 || !int_token(tok[1], lo) || !int_token(tok[2], hi) || !int_token(tok[3], step))
    bad("expected FORMAT MIN MAX STEP with 32-bit integers");
  if (step == 0 || (step > 0 ? hi < lo : hi > lo)) bad("MAX is not reached from MIN by STEP");
  const int64_t count = (hi - lo) / step + 1;
  if (count > kMaxDataFiles) bad("more than " + std::to_string(kMaxDataFiles) + " data files");
  const int64_t end = lo + count * step;  // the value that stops Teem's int loop
  if (end < INT32_MIN || end > INT32_MAX) bad("MIN..MAX by STEP overflows a 32-bit int");
  for (int64_t k = 0; k < count; ++k) {
    char num[32];
    std::snprintf(num, sizeof num, zero_pad ? "%0*d" : "%*d", width, int(lo + k * step));
    check_data_file(spec, header, prefix + num + suffix);
  }
}

void check_data_files(const std::string& spec, const std::string& path) {
  const std::vector<std::string> lines = header_lines(spec, path);
  for (size_t i = 0; i < lines.size(); ++i) {
    auto value = data_file_value(lines[i]);
    if (!value) continue;
    if (value->rfind("LIST", 0) == 0) {  // the names follow, to the end of the header
      for (size_t j = i + 1; j < lines.size(); ++j) check_data_file(spec, path, lines[j]);
      break;
    }
    if (value->find('%') != std::string::npos) check_iterator(spec, path, *value);
    else check_data_file(spec, path, *value);
  }
}

NrrdPtr load(const std::string& spec, const std::string& path, bool header_only) {
  NioPtr nio(nrrdIoStateNew());
  nio->skipData = header_only ? AIR_TRUE : AIR_FALSE;
  NrrdPtr n(nrrdNew());
  // Teem warns on stderr even on success ("finished reading raw data, but
  // file not at EOF"); its errors come through biff.
  nrrdStateVerboseIO = 0;
  StderrCapture quiet;
  const int failed = nrrdLoad(n.get(), path.c_str(), nio.get());
  quiet.finish();
  if (failed != 0)
    fail_volume(spec, std::string(header_only ? "not a readable NRRD file: " : "NRRD data truncated or unreadable: ") + biff_cause());
  return n;
}

}  // namespace

Volume read_nrrd(const std::string& spec, const std::string& path, const VolumeLoadOptions& options) {
  check_data_files(spec, path);
  check_header(spec, *load(spec, path, true), options.max_bytes);
  NrrdPtr n = load(spec, path, false);
  std::array<int, 3> dims = check_header(spec, *n, options.max_bytes);  // the file may have changed
  if (!n->data) fail_volume(spec, "NRRD has no data");
  Samples samples{*sample_type(n->type), n->data};
  return make_volume(spec, dims, samples, spacing_of(*n), options);
}

}  // namespace vpsim::detail

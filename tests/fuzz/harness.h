// The fuzz harness bodies, one function per harness, shared by the libFuzzer
// targets (tests/fuzz/fuzz_*.cpp, clang, -fsanitize=fuzzer) and the replay
// test (tests/fuzz_regression_test.cpp, the normal build), so that a crashing
// input replays through exactly the code that found it.
//
// The contract every harness checks: an input either gives a valid result or
// throws vpsim::InputError. Anything else escaping a harness function (an
// InternalError, std::bad_alloc, std::out_of_range, a toml++ exception, or a
// FuzzBug raised here for a broken invariant) is a bug; so are crashes, leaks,
// hangs and sanitizer reports. docs/reliability.md "Fuzzing" explains each.
#pragma once

#include <unistd.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <typeinfo>
#include <vector>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"

namespace vpsim::fuzz {

// A broken invariant found by a harness (not an input problem).
struct FuzzBug : std::logic_error {
  using std::logic_error::logic_error;
};
[[noreturn]] inline void bug(const std::string& what) { throw FuzzBug(what); }

// Limits: small enough that a header claiming a huge volume is refused by
// max_bytes instead of allocating (the fuzzer also runs with
// -malloc_limit_mb, so an allocation past what these allow is reported).
constexpr uint64_t kFileMaxBytes = uint64_t(16) << 20;  // voxel array of file volumes
constexpr uint64_t kSpecMaxBytes = uint64_t(1) << 20;   // voxel array of builtins

// ---------------------------------------------------------------- scratch files

// One directory per process ($TMPDIR, else /dev/shm, else /tmp), removed at
// exit. Each execution starts by emptying it, so an input sees only the files
// it wrote itself: the result depends on the input alone.
class Scratch {
 public:
  static Scratch& get() {
    static Scratch s;
    return s;
  }
  const std::string& dir() const { return dir_; }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }

  void clear() const {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) std::filesystem::remove_all(e.path(), ec);
  }
  std::string write(const std::string& name, const void* data, size_t size) const {
    std::string p = path(name);
    FILE* f = std::fopen(p.c_str(), "wb");
    if (!f) bug("cannot create scratch file " + p);
    bool ok = size == 0 || std::fwrite(data, 1, size, f) == size;
    ok = std::fclose(f) == 0 && ok;
    if (!ok) bug("cannot write scratch file " + p);
    return p;
  }
  std::string write(const std::string& name, std::string_view text) const {
    return write(name, text.data(), text.size());
  }

  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;

 private:
  Scratch() {
    const char* tmp = std::getenv("TMPDIR");
    std::string base = tmp && *tmp ? tmp : std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
    std::string templ = base + "/vpsim-fuzz-XXXXXX";
    if (!mkdtemp(templ.data())) {
      std::perror(("vpsim fuzz: mkdtemp " + templ).c_str());
      std::abort();
    }
    dir_ = templ;
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  std::string dir_;
};

// ---------------------------------------------------------------- volumes

// What every Volume that load_volume returns must satisfy.
inline void check_volume(const Volume& v, uint64_t max_bytes, const std::string& spec) {
  auto fail = [&](const std::string& what) { bug("load_volume(\"" + spec + "\") returned a bad volume: " + what); };
  for (int d : v.dims)
    if (d < 2) fail("dims below 2");
  if (v.voxel_count() * 2 > max_bytes) fail("voxel array over max_bytes");
  if (v.voxels.size() != v.voxel_count()) fail("voxel array size differs from dims");
  if (v.bits != 8 && v.bits != 12 && v.bits != 16) fail("bits not 8, 12 or 16");
  for (uint16_t x : v.voxels)
    if (x > v.max_value()) fail("voxel above max_value");
  for (double s : v.spacing)
    if (!(std::isfinite(s) && s > 0)) fail("spacing not positive and finite");
  if (!(std::isfinite(v.window[0]) && std::isfinite(v.window[1]) && v.window[0] < v.window[1]))
    fail("window not finite lo < hi");
  if (!(std::isfinite(v.source_range[0]) && std::isfinite(v.source_range[1]) &&
        v.source_range[0] <= v.source_range[1]))
    fail("source_range not finite min <= max");
  if (v.source != spec) fail("source is not the spec");
}

// VPSIM_FUZZ_VERBOSE=1 prints what each input did (for replaying one by hand).
inline bool verbose() {
  static const bool v = std::getenv("VPSIM_FUZZ_VERBOSE") != nullptr;
  return v;
}

// Loads `spec`; a valid volume or InputError, nothing else.
inline void load(const std::string& spec, uint64_t max_bytes) {
  VolumeLoadOptions options;
  options.max_bytes = max_bytes;
  try {
    Volume v = load_volume(spec, options);
    check_volume(v, max_bytes, spec);
    if (verbose())
      std::fprintf(stderr, "vpsim fuzz: %s: ok, %dx%dx%d %s, %d bits\n", spec.c_str(), v.dims[0], v.dims[1],
                   v.dims[2], v.source_type.c_str(), v.bits);
  } catch (const InputError& e) {
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: InputError: %s\n", e.what());
  }
}

inline bool is_gzip(const uint8_t* data, size_t size) { return size >= 2 && data[0] == 0x1f && data[1] == 0x8b; }

// fuzz_nifti: the bytes as a .nii file (.nii.gz when they start with the gzip magic).
inline void nifti(const uint8_t* data, size_t size) {
  const Scratch& s = Scratch::get();
  s.clear();
  load(s.write(is_gzip(data, size) ? "in.nii.gz" : "in.nii", data, size), kFileMaxBytes);
}

// fuzz_nrrd: the bytes as an attached .nrrd; then, if they hold a blank line,
// the text up to it as a detached header in.nhdr and the rest as in.raw (the
// seeds' headers name it with "data file: in.raw"). A header may name any
// other file: see docs/reliability.md for what the reader allows.
inline void nrrd(const uint8_t* data, size_t size) {
  const Scratch& s = Scratch::get();
  s.clear();
  load(s.write("in.nrrd", data, size), kFileMaxBytes);
  std::string_view text(reinterpret_cast<const char*>(data), size);
  size_t cut = text.find("\n\n");
  if (cut == std::string_view::npos) return;
  s.clear();
  s.write("in.raw", data + cut + 2, size - cut - 2);
  load(s.write("in.nhdr", data, cut + 1), kFileMaxBytes);
}

// fuzz_raw, name convention: bytes 0..2 give W, H, D and byte 3 the type of
// a file named v_WxHxD_type.raw holding the remaining bytes.
inline std::string raw_dim_text(uint8_t b) {
  static const char* const kOdd[] = {"0",          "1",          "-2",          "65536",
                                     "2147483647", "2147483648", "4294967298",  "99999999999999999999",
                                     "007",        "+4",         "",            "4 "};
  constexpr size_t kNumOdd = sizeof kOdd / sizeof kOdd[0];
  if (b >= 256 - kNumOdd) return kOdd[b - (256 - kNumOdd)];
  return std::to_string(b % 24);
}

// fuzz_raw, explicit layout: the bytes up to the first newline are the query
// of "in.dat?QUERY", the rest is the file.
inline void raw(const uint8_t* data, size_t size) {
  static const char* const kTypes[] = {"uint8", "int8",    "uint16",  "int16",  "uint32",
                                       "int32", "float32", "float64", "int64",  "UINT8"};
  const Scratch& s = Scratch::get();
  if (size >= 4) {
    s.clear();
    std::string name = "v_" + raw_dim_text(data[0]) + "x" + raw_dim_text(data[1]) + "x" + raw_dim_text(data[2]) +
                       "_" + kTypes[data[3] % 10] + ".raw";
    load(s.write(name, data + 4, size - 4), kFileMaxBytes);
  }
  std::string_view text(reinterpret_cast<const char*>(data), size);
  size_t nl = text.find('\n');
  if (nl == std::string_view::npos) return;
  s.clear();
  std::string path = s.write("in.dat", data + nl + 1, size - nl - 1);
  load(path + "?" + std::string(text.substr(0, nl)), kFileMaxBytes);
}

// Tiny valid files for fuzz_volume_spec to name: x.nii (NIfTI-1 2x2x2
// uint8), x.nrrd, v_2x2x2_uint8.raw and a.raw (needs dims=).
inline void write_spec_files(const Scratch& s) {
  std::vector<uint8_t> nii(352 + 8, 0);
  auto put32 = [&](size_t at, int32_t v) { std::memcpy(&nii[at], &v, 4); };
  auto put16 = [&](size_t at, int16_t v) { std::memcpy(&nii[at], &v, 2); };
  auto putf = [&](size_t at, float v) { std::memcpy(&nii[at], &v, 4); };
  put32(0, 348);                                    // sizeof_hdr
  put16(40, 3), put16(42, 2), put16(44, 2), put16(46, 2);  // dim[0..3]
  for (int i = 4; i < 8; ++i) put16(40 + 2 * size_t(i), 1);
  put16(70, 2), put16(72, 8);                       // datatype DT_UINT8, bitpix
  for (int i = 0; i < 4; ++i) putf(76 + 4 * size_t(i), 1.0f);  // pixdim[0..3]
  putf(108, 352.0f);                                // vox_offset
  std::memcpy(&nii[344], "n+1\0", 4);
  for (int i = 0; i < 8; ++i) nii[352 + size_t(i)] = uint8_t(i * 30);
  s.write("x.nii", nii.data(), nii.size());
  const uint8_t bytes[8] = {0x00, 0x10, 0x20, 0x30, 0x40, 0x50, 0x60, 0x70};
  std::string nrrd = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n";
  nrrd.append(reinterpret_cast<const char*>(bytes), sizeof bytes);
  s.write("x.nrrd", nrrd);
  s.write("v_2x2x2_uint8.raw", bytes, sizeof bytes);
  s.write("a.raw", bytes, sizeof bytes);
}

// A file part of a spec the harness lets through: a plain name in the
// scratch directory, never a path elsewhere on the host.
inline bool safe_name(std::string_view name) {
  if (name.empty() || name.size() > 64 || name == "." || name == "..") return false;
  for (char c : name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-')) return false;
  return true;
}

// fuzz_volume_spec: the bytes as a spec. "builtin:..." goes to load_volume as
// it is (max_bytes 1 MiB); a file spec only when its path is a plain name,
// which is looked up in the scratch directory holding write_spec_files.
inline void volume_spec(const uint8_t* data, size_t size) {
  std::string spec(reinterpret_cast<const char*>(data), size);
  if (is_builtin_spec(spec)) return load(spec, kSpecMaxBytes);
  size_t q = spec.find('?');
  if (!safe_name(std::string_view(spec).substr(0, q))) return;
  const Scratch& s = Scratch::get();
  s.clear();
  write_spec_files(s);
  load(s.path(spec), kSpecMaxBytes);
}

// ---------------------------------------------------------------- scenes

// parse_scene(scene_to_toml(s)) must give s back, and the same text again.
inline void check_round_trip(const Scene& s) {
  const std::string text = scene_to_toml(s);
  Scene back;
  try {
    back = parse_scene(text, "<resolved>");
  } catch (const InputError& e) {
    bug(std::string("parse_scene rejects scene_to_toml's output: ") + e.what() + "\n" + text);
  }
  if (!(back == s)) bug("parse_scene(scene_to_toml(s)) != s; the text was:\n" + text);
  if (scene_to_toml(back) != text) bug("scene_to_toml is not stable across a round trip:\n" + text);
}

inline void parse_and_check(const std::string& text, const std::vector<std::string>& overrides) {
  Scene s;
  try {
    s = parse_scene(text, "fuzz.toml", overrides);
  } catch (const InputError& e) {
    if (verbose()) std::fprintf(stderr, "vpsim fuzz: InputError: %s\n", e.what());
    return;
  }
  check_round_trip(s);
  if (verbose()) std::fprintf(stderr, "vpsim fuzz: scene ok (%zu overrides), round trip ok\n", overrides.size());
}

// The input of a text-and-overrides harness (fuzz_scene, fuzz_hw_config):
// parse(text, overrides) with the bytes as the text and no overrides; then,
// if they hold NUL bytes, with the part before the first NUL as the text
// and up to 4 further NUL-separated parts as the overrides.
template <class F>
void text_and_overrides(const uint8_t* data, size_t size, F parse) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  parse(all, std::vector<std::string>{});
  size_t nul = all.find('\0');
  if (nul == std::string::npos) return;
  std::vector<std::string> overrides;
  for (size_t b = nul + 1; overrides.size() < 4;) {
    size_t e = all.find('\0', b);
    overrides.push_back(all.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  parse(all.substr(0, nul), overrides);
}

// fuzz_scene: TOML text and "-p" overrides (text_and_overrides).
inline void scene(const uint8_t* data, size_t size) { text_and_overrides(data, size, parse_and_check); }

// ---------------------------------------------------------------- leaks

// Teem 1.12 leaks on many of its error paths: its gzip decoder returns from
// corrupt or truncated data without closing its gzip stream, and its header
// parser drops half-built arrays on a bad field (both found by fuzzing,
// docs/reliability.md "Fuzzing"). vpsim cannot free what Teem loses and does
// not re-implement Teem's grammar to avoid it; the leaks are small and a
// failed load ends the command. So LeakSanitizer is told to ignore what is
// allocated inside nrrdLoad (through __lsan_default_suppressions in
// fuzz_nrrd.cpp and tests/fuzz_regression_test.cpp). Teem has no frame
// pointers, so this needs the slow unwinder (kAsanOptions) to see nrrdLoad
// on the stack. Everything vpsim allocates itself, including its own Teem
// objects (nrrdNew, nrrdIoStateNew: called outside nrrdLoad), stays checked.
inline constexpr const char kLsanSuppressions[] = "leak:nrrdLoad\n";
inline constexpr const char kAsanOptions[] = "fast_unwind_on_malloc=0";

// ---------------------------------------------------------------- libFuzzer

// The body of LLVMFuzzerTestOneInput: any exception escaping the harness is a
// bug, reported with its type and message, then a trap (libFuzzer saves the
// input as crash-*).
template <class F>
int run(F harness, const uint8_t* data, size_t size) {
  try {
    harness(data, size);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nvpsim fuzz: BUG: %s escaped: %s\n", typeid(e).name(), e.what());
    __builtin_trap();
  } catch (...) {
    std::fprintf(stderr, "\nvpsim fuzz: BUG: a non-std exception escaped\n");
    __builtin_trap();
  }
  return 0;
}

}  // namespace vpsim::fuzz

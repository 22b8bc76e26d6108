// Replays every fuzzing input kept in the repository through the same
// harness bodies libFuzzer runs (tests/fuzz/harness.h), in the normal build:
// the seed corpora tests/fuzz/corpus/<harness>/ and every input that ever
// crashed, leaked or hung a harness, tests/fuzz/regressions/<harness>/.
// Each must give a valid result or an InputError, nothing else
// (docs/reliability.md "Fuzzing").
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "tests/fuzz/harness.h"
#include "tests/fuzz/harness_hw.h"

// In a sanitizer build: ignore the Teem leaks the NRRD inputs replay
// (harness.h kLsanSuppressions); a plain build never calls these.
extern "C" const char* __lsan_default_suppressions() { return vpsim::fuzz::kLsanSuppressions; }
extern "C" const char* __asan_default_options() { return vpsim::fuzz::kAsanOptions; }

namespace {

namespace fs = std::filesystem;

const fs::path kFuzzDir = fs::path(VPSIM_TESTS_DIR) / "fuzz";

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file()) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<uint8_t> read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void replay(const fs::path& file, void (*harness)(const uint8_t*, size_t)) {
  std::vector<uint8_t> bytes = read_bytes(file);
  try {
    harness(bytes.data(), bytes.size());
  } catch (const std::exception& e) {
    ADD_FAILURE() << file.string() << ": " << typeid(e).name() << " escaped: " << e.what();
  }
}

// The seeds (at least one per harness) and the regressions (maybe none).
void replay_all(const std::string& name, void (*harness)(const uint8_t*, size_t)) {
  std::vector<fs::path> seeds = files_in(kFuzzDir / "corpus" / name);
  EXPECT_FALSE(seeds.empty()) << "no seed corpus in " << (kFuzzDir / "corpus" / name);
  for (const fs::path& f : seeds) replay(f, harness);
  for (const fs::path& f : files_in(kFuzzDir / "regressions" / name)) replay(f, harness);
}

TEST(FuzzRegression, Nifti) { replay_all("fuzz_nifti", vpsim::fuzz::nifti); }
TEST(FuzzRegression, Nrrd) { replay_all("fuzz_nrrd", vpsim::fuzz::nrrd); }
TEST(FuzzRegression, Raw) { replay_all("fuzz_raw", vpsim::fuzz::raw); }
TEST(FuzzRegression, VolumeSpec) { replay_all("fuzz_volume_spec", vpsim::fuzz::volume_spec); }
TEST(FuzzRegression, Scene) { replay_all("fuzz_scene", vpsim::fuzz::scene); }
TEST(FuzzRegression, HwConfig) { replay_all("fuzz_hw_config", vpsim::fuzz::hw_config); }

// The Teem hazards that vpsim validates before Teem sees a header
// (golden/volumes/volume_nrrd.cpp): each is refused with an InputError naming it.
TEST(FuzzRegression, NrrdDataFileFieldsAreValidated) {
  const vpsim::fuzz::Scratch& s = vpsim::fuzz::Scratch::get();
  const std::string head = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n";
  const std::pair<std::string, std::string> cases[] = {
      {"data file: in%d%s 1 2 1", "must be %% or the one %d"},
      {"data file: in%099d 1 2 1", "must be %% or the one %d"},
      {"data file: in%11d 1 2 1", "width over 10"},
      {"data file: in%d 0 2147483647 1", "more than 65536 data files"},
      {"data file: in%d 2147483646 2147483647 1", "overflows a 32-bit int"},
      {"data file: in%d 2 1 1", "not reached from MIN"},
      {"data file: in%d%d 1 2 1", "exactly one %d"},
      {"data file: -", "standard input"},
      {"DataFile: /dev/null", "not a regular file"},
      {"data file: LIST\nin.raw\n/dev/zero", "'/dev/zero' is not a regular file"},
      {"data file: .", "not a regular file"},
  };
  for (const auto& [field, phrase] : cases) {
    s.clear();
    s.write("in.raw", std::string(8, 'x'));
    std::string spec = s.write("in.nhdr", head + field + "\n");
    try {
      vpsim::load_volume(spec);
      ADD_FAILURE() << "no error for " << field;
    } catch (const vpsim::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << field << ": " << e.what();
    }
  }
  // What stays allowed: a plain name, LIST, and a well-formed iterator
  // (here two 2x2x1 slabs, p01.raw and p02.raw).
  for (const char* field : {"data file: in.raw", "data file: ./in.raw", "data file: LIST 3\nin.raw",
                            "data file: p%02d.raw 1 2 1 2"}) {
    s.clear();
    s.write("in.raw", std::string(8, 'x'));
    s.write("p01.raw", std::string(4, 'x'));
    s.write("p02.raw", std::string(4, 'y'));
    std::string spec = s.write("in.nhdr", head + field + "\n");
    EXPECT_NO_THROW(vpsim::load_volume(spec)) << field;
  }
}

// The text vpsim checks before toml++ 3.3.0 sees it (golden/input/toml_text.h
// toml_safe_text): non-ASCII outside strings and comments is a syntax error
// of ours, valid TOML keeps its meaning, overrides must be UTF-8.
TEST(FuzzRegression, SceneTextIsCheckedBeforeToml) {
  auto error_of = [](const std::string& text, const std::vector<std::string>& overrides = {}) {
    try {
      vpsim::parse_scene(text, "s.toml", overrides);
    } catch (const vpsim::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(error_of("\xc3\xa9 = 1\n"), "s.toml:1:1: non-ASCII character outside a string or comment");
  EXPECT_EQ(error_of("[view]\nazimuth = 1\xc3\x97\n"),
            "s.toml:2:12: non-ASCII character outside a string or comment");
  EXPECT_NE(error_of("[volume]\nsource = \"\"\"\\\xc3\xa9\"\"\"\n").find("invalid escape"), std::string::npos);
  // A quote inside a bare value opens no string: toml++ reads the value on
  // to the U+00D7 (found by fuzz_hw_config). Nor after a closing quote.
  EXPECT_EQ(error_of("[view]\nazimuth = 0.9'9\xc3\x97\n"), "s.toml:2:16: non-ASCII character outside a string or comment");
  EXPECT_EQ(error_of("view.azimuth = 1.\"\xc3\x97\"\n"), "s.toml:1:19: non-ASCII character outside a string or comment");
  EXPECT_EQ(error_of("view = {azimuth = [1, 2.'\xc3\x97']}\n"),
            "s.toml:1:26: non-ASCII character outside a string or comment");
  EXPECT_EQ(error_of("a = 'x''\xc3\x97'\n"), "s.toml:1:9: non-ASCII character outside a string or comment");
  EXPECT_NE(error_of("", {"volume.source=a\xf4sb"}).find("not valid UTF-8"), std::string::npos);
  // Valid TOML means what it meant: comments, strings, and the character
  // after a line-ending backslash (passed to toml++ as \u00E9).
  vpsim::Scene s = vpsim::parse_scene(
      "# r\xc3\xa9sum\xc3\xa9\n[volume]\nsource = \"\"\"\\\n   \xc3\xa9t\xc3\xa9.nii\"\"\"  # \xc2\xa7\n", "s.toml");
  EXPECT_EQ(s.volume.source, "\xc3\xa9t\xc3\xa9.nii");
  EXPECT_EQ(vpsim::parse_scene("volume.source = '\xc2\xa7.nii'\n", "s.toml").volume.source, "\xc2\xa7.nii");
  EXPECT_EQ(vpsim::parse_scene("volume={source=\"\xc2\xa7.nii\"}\n", "s.toml").volume.source, "\xc2\xa7.nii");
  EXPECT_EQ(vpsim::parse_scene("[volume]\nsource='''\xc2\xa7.nii'''\n", "s.toml").volume.source, "\xc2\xa7.nii");
  // A dotted key may quote a part (unknown here, but no syntax error).
  EXPECT_NE(error_of("view.'\xc3\xa9' = 1\n").find("unknown key"), std::string::npos) << error_of("view.'\xc3\xa9' = 1\n");
  EXPECT_NE(error_of("view = {a.'\xc3\xa9' = 1}\n").find("unknown key"), std::string::npos);
  EXPECT_EQ(vpsim::parse_scene("\xef\xbb\xbf[view]\nwidth = 64\n", "s.toml").view.width, 64);  // BOM
  EXPECT_EQ(vpsim::parse_scene("", "s.toml", {"volume.source=\xc3\xa9.nii"}).volume.source, "\xc3\xa9.nii");
}

}  // namespace

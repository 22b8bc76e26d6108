// The input side of docs/reliability.md "Inputs": every file vpsim opens
// goes through one guarded path (regular files only, a size limit, no
// blocking, a symbolic-link loop named as such); running out of memory is an
// input error naming the size; error messages quote input escaped and
// bounded, never a line of an unrelated file; library chatter stays off
// stderr; and the smaller header and override cases. Each issue reproducer
// is one test, through the vpsim binary where the command is the point.
#include <nifti1_io.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/quote.h"
#include "golden/scene/scene.h"
#include "golden/arith/transfer.h"
#include "golden/volumes/volume.h"
#include "hwmodel/hw_config.h"
#include "tests/command_util.h"
#include "tests/input_error.h"
#include "tests/nifti_header.h"
#include "tools/fps_set.h"
#include "traces/images/image_io.h"

namespace {

namespace fs = std::filesystem;
using namespace vpsim;
using vpsim::test::vpsim_exec;

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

class Inputs : public vpsim::test::ScratchDirTest {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& bytes) const {
    std::ofstream out(path(name), std::ios::binary);
    out << bytes;
  }
  // `vpsim ARGS` under a 20 s alarm: exit 2, one line "vpsim: error: ..."
  // holding every phrase, quickly; returns stderr.
  std::string expect_exit2(const std::vector<std::string>& args, const std::vector<std::string>& phrases) {
    const auto r = vpsim_exec(dir_, args, 20);
    std::string cmd;
    for (const auto& a : args) cmd += quote_input(a) + " ";
    EXPECT_EQ(r.code, 2) << cmd << ": " << (r.code == -1 ? "killed (blocked?)" : r.err);
    EXPECT_EQ(r.err.rfind("vpsim: error: ", 0), 0u) << cmd << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << cmd << ": " << r.err;
    for (const auto& p : phrases) EXPECT_NE(r.err.find(p), std::string::npos) << cmd << ": no '" << p << "' in " << r.err;
    EXPECT_LT(r.seconds, 10) << cmd;
    return r.err;
  }
};

using vpsim::test::input_error_of;

void expect_has(const std::string& msg, const std::vector<std::string>& phrases) {
  for (const auto& p : phrases) EXPECT_NE(msg.find(p), std::string::npos) << "no '" << p << "' in: " << msg;
}

// No control character at all, and so no NUL either.
void expect_clean(const std::string& text) {
  for (unsigned char c : text)
    EXPECT_FALSE((c < 0x20 && c != '\n') || c == 0x7F) << "control byte " << int(c) << " in: " << quote_input(text);
}

// ---- a NIfTI-1 file with one field changed ----------------------------------

// The header, the empty extension block and (unless `header_only`) the data.
std::string nifti1(const std::function<void(nifti_1_header&)>& edit, std::array<int, 3> dims = {4, 4, 4},
                   bool header_only = false) {
  nifti_1_header h = vpsim::test::plain_nifti1_header(dims, DT_UINT8, 8);
  edit(h);
  std::string bytes(reinterpret_cast<const char*>(&h), sizeof h);
  bytes.resize(352, '\0');
  if (!header_only) bytes.append(size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]), '\x07');
  return bytes;
}

// ---- a PNG written chunk by chunk (any IHDR, a tiny IDAT) --------------------

std::string png_chunk(const char* type, const std::string& data) {
  std::string c;
  const uint32_t n = uint32_t(data.size());
  for (int s = 24; s >= 0; s -= 8) c += char((n >> s) & 0xFF);
  const std::string body = std::string(type, 4) + data;
  c += body;
  const uint32_t crc = uint32_t(crc32(0, reinterpret_cast<const Bytef*>(body.data()), uInt(body.size())));
  for (int s = 24; s >= 0; s -= 8) c += char((crc >> s) & 0xFF);
  return c;
}

std::string png(uint32_t width, uint32_t height, uint8_t bit_depth) {
  std::string ihdr;
  for (uint32_t v : {width, height})
    for (int s = 24; s >= 0; s -= 8) ihdr += char((v >> s) & 0xFF);
  ihdr += char(bit_depth);
  ihdr += std::string("\x02\x00\x00\x00", 4);  // RGB, deflate, adaptive filter, no interlace
  const std::string raw(width * height <= 64 ? height * (1 + 3 * width) : 4, '\0');
  uLongf len = compressBound(uLong(raw.size()));
  std::string idat(len, '\0');
  compress(reinterpret_cast<Bytef*>(idat.data()), &len, reinterpret_cast<const Bytef*>(raw.data()), uLong(raw.size()));
  idat.resize(len);
  return "\x89PNG\r\n\x1a\n" + png_chunk("IHDR", ihdr) + png_chunk("IDAT", idat) + png_chunk("IEND", "");
}

// ============================================================================
// Item 3: special files, size limits, symbolic-link loops, set files.

TEST_F(Inputs, CompareAndFpsRefuseSpecialFilesWithoutBlocking) {
  ASSERT_EQ(mkfifo(path("fifo").c_str(), 0600), 0);
  write("a.png", png(2, 2, 8));
  fs::create_directories(dir_ / "setdir.toml");
  expect_exit2({"compare", "/dev/zero", path("a.png")}, {"/dev/zero: is a character device, not a regular file"});
  expect_exit2({"compare", path("fifo"), path("a.png")}, {"fifo: is a FIFO (named pipe), not a regular file"});
  expect_exit2({"compare", path("a.png"), path("fifo")}, {"fifo: is a FIFO (named pipe)"});
  expect_exit2({"fps", "--set", path("fifo")}, {"fifo: is a FIFO (named pipe), not a regular file (set files"});
  expect_exit2({"fps", "--set", "/dev/zero"}, {"/dev/zero: is a character device"});
  expect_exit2({"fps", "--set", path("setdir.toml")}, {"setdir.toml: is a directory, not a regular file"});
}

TEST_F(Inputs, EveryReaderRefusesAFileOverItsLimitBeforeReading) {
  // Sparse files: the size is what is checked, nothing is read.
  for (const char* name : {"big.toml", "big.txt", "big_4x4x4_uint8.raw"}) {
    write(name, "");
    fs::resize_file(path(name), kMaxTextFileBytes + 1);
  }
  expect_has(input_error_of([&] { load_scene_file(path("big.toml")); }),
             {"big.toml: the file is 16777217 bytes, over the limit of 16777216 bytes for scene files"});
  expect_has(input_error_of([&] { read_tf_table_file(path("big.txt"), 256); }), {"big.txt", "over the limit", "table files"});
  expect_has(input_error_of([&] { hw::load_hw_config(path("big.toml")); }), {"big.toml", "over the limit", "hardware configs"});
  expect_has(input_error_of([&] { load_set(path("big.toml")); }), {"big.toml", "over the limit", "set files"});
  VolumeLoadOptions tiny;
  tiny.max_bytes = 1024;  // volume files: 5 budgets + 1 MiB
  expect_has(input_error_of([&] { load_volume(path("big_4x4x4_uint8.raw"), tiny); }),
             {"over the limit of 1053696 bytes for volume files"});
}

TEST_F(Inputs, ASymbolicLinkLoopIsNamedAsSuch) {
  fs::create_symlink(path("loop_b.nii"), path("loop_a.nii"));
  fs::create_symlink(path("loop_a.nii"), path("loop_b.nii"));
  const std::string loop = "a symbolic link loop";
  expect_has(input_error_of([&] { load_volume(path("loop_a.nii")); }), {"loop_a.nii: " + loop});
  expect_has(input_error_of([&] { load_scene_file(path("loop_a.nii")); }), {loop});
  expect_has(input_error_of([&] { read_tf_table_file(path("loop_a.nii"), 256); }), {loop});
  expect_has(input_error_of([&] { hw::load_hw_config(path("loop_a.nii")); }), {loop});
  expect_has(input_error_of([&] { load_set(path("loop_a.nii")); }), {loop});
  expect_has(input_error_of([&] { read_image(path("loop_a.nii")); }), {loop});
  expect_has(input_error_of([&] { load_volume(path("absent.nii")); }), {"absent.nii: file not found"});
}

TEST_F(Inputs, SetFilesGoThroughTomlSafeText) {
  // U+00D7 outside a string: toml++ 3.3.0's undefined behaviour (finding 8).
  const std::string msg = input_error_of([] { parse_set("description = \"x\"\n\xC3\x97 = 1\n", "s", "s.toml"); });
  expect_has(msg, {"s.toml:2:1: non-ASCII character outside a string or comment"});
  const FpsSet ok = parse_set("entries = [{ name = \"a\", hw = \"vp500\" }]\n", "s", "/x/s.toml");
  ASSERT_EQ(ok.entries.size(), 1u);
  EXPECT_EQ(ok.entries[0].hw, "vp500");
}

// ============================================================================
// Item 4: memory.

TEST_F(Inputs, AnImageOverTheBudgetIsRefusedBeforeDecoding) {
  write("huge.png", png(100000, 100000, 8));
  EXPECT_LT(fs::file_size(path("huge.png")), 100u);
  write("small.png", png(2, 2, 8));
  expect_exit2({"compare", path("huge.png"), path("small.png")},
               {"huge.png is 100000x100000, over the image budget of 268435456 pixels"});
}

TEST_F(Inputs, OutOfMemoryIsAnInputErrorNamingTheSize) {
  if (kSanitized) GTEST_SKIP() << "an address-space limit and the sanitizers' shadow memory do not mix";
  // The final image alone is 16384² × 16 bytes = 4 GiB, over a 2 GiB address space.
  const std::string cmd = "ulimit -v 2097152 && " + std::string(VPSIM_BINARY) +
                          " golden --volume 'builtin:sphere?n=8' -p view.width=16384 -p view.height=16384 --out " +
                          path("out") + " > /dev/null 2> " + path("err.txt");
  const int status = std::system(cmd.c_str());
  const std::string err = vpsim::test::slurp(dir_ / "err.txt");
  ASSERT_TRUE(WIFEXITED(status)) << err;
  EXPECT_EQ(WEXITSTATUS(status), 2) << err;
  expect_has(err, {"vpsim: error: out of memory: a 16384x16384 image needs 4294967296 bytes (4096 MiB)"});
  EXPECT_FALSE(fs::exists(path("out")));
}

// A .nii.gz of 2 MB claiming 1290³ voxels: over the default budget, refused
// from its header (it cost 56 s and 6.4 GB with the old 4 GiB default).
TEST_F(Inputs, ACompressedVolumeIsCheckedBeforeDecompression) {
  auto gz = [&](const std::string& name, const std::string& bytes) {
    gzFile f = gzopen(path(name).c_str(), "wb");
    ASSERT_NE(f, nullptr);
    ASSERT_EQ(gzwrite(f, bytes.data(), unsigned(bytes.size())), int(bytes.size()));
    gzclose(f);
  };
  // The header only: the data is never reached.
  gz("big.nii.gz", nifti1([](nifti_1_header&) {}, {1290, 1290, 1290}, true));
  expect_exit2({"info", path("big.nii.gz")}, {"big.nii.gz: dims 1290x1290x1290 need 6440067000 bytes to load (2-byte voxels and the file's 1-byte samples), over the limit"});
  // 400³ uint8 is within the budget, but 64 MB cannot come out of a file
  // of a few hundred bytes: refused before anything is decompressed.
  gz("claim.nii.gz", nifti1([](nifti_1_header&) {}, {400, 400, 400}, true) + std::string(4096, '\0'));
  expect_has(input_error_of([&] { load_volume(path("claim.nii.gz")); }),
             {"64000000 bytes of uint8 data cannot come from a", "gzip file (deflate expands at most 1032 to 1)"});
}

// ============================================================================
// Item 7: what messages quote.

TEST(Quote, EscapesControlsAndBoundsLength) {
  EXPECT_EQ(quote_input("a\x1b[31mb\x07"), "a\\x1b[31mb\\x07");
  EXPECT_EQ(quote_input(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(quote_input("\xC2\x9B" "2J"), "\\u009b2J");  // C1 CSI as UTF-8
  EXPECT_EQ(quote_input("\xFF\xC3"), "\\xff\\xc3");      // not UTF-8
  EXPECT_EQ(quote_input("caf\xC3\xA9 \xE2\x9C\x93"), "caf\xC3\xA9 \xE2\x9C\x93");
  EXPECT_EQ(quote_input("a\nb"), "a\\x0ab");
  EXPECT_EQ(escape_controls("a\nb\tc", true), "a b c");
  const std::string long_path = std::string(1, '/').append(100, 'a').append(5'000'000, 'm').append(100, 'z');
  const std::string q = quote_input(long_path);
  EXPECT_EQ(q, std::string(1, '/').append(59, 'a').append("...(5000201 bytes)...").append(60, 'z'));
  // A cut never splits an escape.
  const std::string escapes(300, '\x1b');
  const std::string e = quote_input(escapes);
  EXPECT_EQ(e.substr(0, 8), "\\x1b\\x1b");
  EXPECT_EQ(e.substr(e.size() - 4), "\\x1b");
  EXPECT_EQ(e.find("\\x1b...") + 4, e.find("..."));
  // Every InputError is one line with no control byte; a NUL does not cut it.
  const InputError err(std::string("x\0y\x1b\nz", 6));
  EXPECT_STREQ(err.what(), "x\\x00y\\x1b z");
}

TEST_F(Inputs, ATableFileNamedByMistakeIsNeverQuoted) {
  write("secret.txt", "root:x:0:0:secret-first-line:/root:/bin/bash\nline two\n");
  write("escapes.txt", "0 0 0 \x1b]0;owned\x07\n");
  write("binary.txt", std::string("0 0 0 1\n\0\0\x1b[2J", 13));
  const std::string secret = input_error_of([&] { read_tf_table_file(path("secret.txt"), 256); });
  expect_has(secret, {"secret.txt:1: the 1st value is not a number"});
  EXPECT_EQ(secret.find("root"), std::string::npos) << secret;
  EXPECT_EQ(secret.find("secret-first-line"), std::string::npos) << secret;
  const std::string esc = input_error_of([&] { read_tf_table_file(path("escapes.txt"), 256); });
  expect_has(esc, {"escapes.txt:1: the 4th value is not a number"});
  EXPECT_EQ(esc.find("owned"), std::string::npos) << esc;
  expect_has(input_error_of([&] { read_tf_table_file(path("binary.txt"), 256); }), {"binary.txt: not a text file"});
  if (fs::is_regular_file("/etc/passwd")) {
    const std::string err = expect_exit2(
        {"golden", "--volume", "builtin:sphere?n=8", "-p", "classification.table_file=\"/etc/passwd\"", "--out", "o"},
        {"/etc/passwd:1:"});
    EXPECT_EQ(err.find("root:"), std::string::npos) << err;
  }
}

TEST_F(Inputs, ControlCharactersInArgumentsAreEscaped) {
  const std::string esc = "\x1b]0;owned\x07";
  for (const std::string& e :
       {expect_exit2({"golden", "-p", "view." + esc + "=1", "--out", "o"}, {"view.\\x1b]0;owned\\x07"}),
        expect_exit2({"golden", "--volume", path(esc + ".nii"), "--out", "o"}, {"\\x1b]0;owned\\x07.nii: file not found"}),
        expect_exit2({"run", "--volume", "builtin:sphere?n=8", "-H", "memory.layout=" + esc, "--out", "o"},
                     {"'\\x1b]0;owned\\x07' is not one of linear"}),
        expect_exit2({"run", "--volume", "builtin:sphere?n=8", "-H", esc + "=1", "--out", "o"}, {"\\x1b]0;owned\\x07"})})
    expect_clean(e);
}

TEST_F(Inputs, ALongPathIsShortenedInTheMiddle) {
  const std::string source = std::string(1, '/').append(5 << 20, 'p').append(".nii");
  write("long.toml", "[volume]\nsource = \"" + source + "\"\n");
  const std::string err = expect_exit2({"golden", "--scene", path("long.toml"), "--out", "o"}, {"...(5242885 bytes)...", ".nii"});
  EXPECT_LT(err.size(), 400u) << err.substr(0, 400);
}

// ============================================================================
// Item 8: library chatter.

TEST_F(Inputs, LibraryMessagesStayOffStderr) {
  write("badtype.nii", nifti1([](nifti_1_header& h) { h.datatype = 9999; }));
  const std::string nifti = expect_exit2({"info", path("badtype.nii")},
                                          {"unsupported NIfTI data type 9999 (not a NIfTI data type"});
  EXPECT_EQ(nifti.find("** ERROR"), std::string::npos) << nifti;
  write("ihdr.png", png(2, 2, 3));  // bit depth 3: "Invalid IHDR data"
  write("small.png", png(2, 2, 8));
  const std::string libpng = expect_exit2({"compare", path("ihdr.png"), path("small.png")}, {"cannot read image", "ihdr.png"});
  EXPECT_EQ(libpng.find("libpng error"), std::string::npos) << libpng;
  // Data followed by more bytes: Teem warns "file not at EOF" on a good read.
  write("extra.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n" + std::string(8, '\x05') + "trailing");
  const auto r = vpsim_exec(dir_, {"info", path("extra.nrrd")}, 20);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

// ============================================================================
// Item 9: the smaller cases.

TEST_F(Inputs, NiftiHeaderFieldsAreJudgedByWhatTheyAre) {
  struct Case {
    const char* name;
    std::function<void(nifti_1_header&)> edit;
    std::string phrase;
  };
  const Case cases[] = {
      {"neg.nii", [](nifti_1_header& h) { h.vox_offset = -1; }, "vox_offset = -1.000000 is not a byte offset"},
      {"nan.nii", [](nifti_1_header& h) { h.vox_offset = std::nanf(""); }, "is not a byte offset"},
      {"zero.nii", [](nifti_1_header& h) { h.vox_offset = 0; }, "starts the data inside the 348-byte header"},
      {"inf.nii", [](nifti_1_header& h) { h.pixdim[1] = std::numeric_limits<float>::infinity(); },
       "spacing along x in the file is inf"},
      {"big.nii", [](nifti_1_header& h) { h.pixdim[2] = 3e38f; }, "spacing along y in the file is 3e+38"},
      {"pnan.nii", [](nifti_1_header& h) { h.pixdim[3] = std::nanf(""); }, "spacing along z in the file is nan"},
  };
  for (const Case& c : cases) {
    write(c.name, nifti1(c.edit));
    const std::string msg = input_error_of([&] { load_volume(path(c.name)); });
    expect_has(msg, {c.name, c.phrase});
    EXPECT_EQ(msg.find("memory budget"), std::string::npos) << msg;
  }
  // A pixdim of 0 stays "not given" (1 mm); an ordinary file loads.
  write("zero_pixdim.nii", nifti1([](nifti_1_header& h) { h.pixdim[1] = 0; }));
  EXPECT_EQ(load_volume(path("zero_pixdim.nii")).spacing, (std::array<double, 3>{1, 1, 1}));
}

TEST_F(Inputs, OutOfRangeNumbersInOverridesSaySo) {
  expect_has(input_error_of([] { default_scene({"view.azimuth=1e309"}); }),
             {"override \"view.azimuth=1e309\": 1e309 is out of range for a float"});
  expect_has(input_error_of([] { hw::load_hw_config("vp500", {"seed=18446744073709551615"}); }),
             {"18446744073709551615 is out of range for an integer"});
  // A string that only looks odd is still a string where one is wanted.
  EXPECT_EQ(default_scene({"volume.source=builtin:sphere?n=8"}).volume.source, "builtin:sphere?n=8");
}

TEST_F(Inputs, ATableNameGivenAValueIsNotAnUnknownKey) {
  const std::string msg = input_error_of([] { hw::parse_hw_config("memory = 5\n", "hw.toml", {}); });
  expect_has(msg, {"memory: hw.toml: expected a table ([memory] or memory.KEY = ...), got an integer"});
  EXPECT_EQ(msg.find("unknown key"), std::string::npos) << msg;
}

}  // namespace

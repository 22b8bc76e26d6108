// Volume loading: every reader round-trips a file written here at test time,
// the conversion rule, the built-in signals, and every bad-input case.
#include <gtest/gtest.h>
#include <nifti2_io.h>
#include <teem/nrrd.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "golden/volumes/builtin.h"
#include "golden/input/errors.h"
#include "golden/volumes/volume.h"

namespace fs = std::filesystem;
using namespace vpsim;

namespace {

// ---- helpers ---------------------------------------------------------------

class VolumeFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = fs::temp_directory_path() /
           ("vpsim_volume_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

void write_bytes(const std::string& path, const void* data, size_t size) {
  std::ofstream out(path, std::ios::binary);
  out.write(static_cast<const char*>(data), std::streamsize(size));
  ASSERT_TRUE(out.good()) << path;
}

template <typename T>
void write_vector(const std::string& path, const std::vector<T>& v, size_t header_bytes = 0) {
  std::vector<char> bytes(header_bytes, 'H');
  bytes.resize(header_bytes + v.size() * sizeof(T));
  std::memcpy(bytes.data() + header_bytes, v.data(), v.size() * sizeof(T));
  write_bytes(path, bytes.data(), bytes.size());
}

void write_text(const std::string& path, const std::string& text) { write_bytes(path, text.data(), text.size()); }

template <typename T>
std::vector<T> pattern(size_t n, int64_t lo, int64_t hi) {
  std::vector<T> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = T(lo + int64_t((i * 7919) % size_t(hi - lo + 1)));
  return v;
}

template <typename T>
std::vector<T> to_big_endian(std::vector<T> v) {
  if constexpr (std::endian::native == std::endian::little)
    for (T& x : v) {
      auto* b = reinterpret_cast<unsigned char*>(&x);
      std::reverse(b, b + sizeof(T));
    }
  return v;
}

struct NiftiFile {
  std::array<int64_t, 7> dims{2, 2, 2, 1, 1, 1, 1};  // nx..nw
  int datatype = DT_UINT8;
  const void* data = nullptr;  // nvox * nbyper bytes, or zeros if null
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  double slope = 0.0, inter = 0.0;
};

// NIfTI-1 through nifti_image_write (.nii or .nii.gz by the name).
void write_nifti(const std::string& path, const NiftiFile& f) {
  int64_t ndim = 7;
  while (ndim > 1 && f.dims[ndim - 1] <= 1) --ndim;
  int64_t dims[8] = {ndim};
  for (int i = 0; i < 7; ++i) dims[i + 1] = f.dims[i];
  nifti_image* nim = nifti_make_new_nim(dims, f.datatype, 1);
  ASSERT_NE(nim, nullptr);
  if (f.data) std::memcpy(nim->data, f.data, size_t(nim->nvox) * size_t(nim->nbyper));
  nim->pixdim[1] = nim->dx = f.spacing[0];
  nim->pixdim[2] = nim->dy = f.spacing[1];
  nim->pixdim[3] = nim->dz = f.spacing[2];
  nim->scl_slope = f.slope;
  nim->scl_inter = f.inter;
  ASSERT_EQ(nifti_set_filenames(nim, path.c_str(), 0, 1), 0);
  nifti_image_write(nim);
  nifti_image_free(nim);
  ASSERT_TRUE(fs::exists(path)) << path;
}

// A NIfTI-1 or -2 file built from niftilib's own header conversion, for what
// nifti_image_write cannot produce here: NIfTI-2 single files (libnifti2
// 3.0.1 writes them with a zero vox_offset), big-endian files, and headers
// whose dims are too large to write data for (f.data == nullptr: no data).
void write_nifti_by_hand(const std::string& path, const NiftiFile& f, int version, bool big_endian = false) {
  nifti_image* nim = nifti_simple_init_nim();
  nim->dim[0] = 7;
  while (nim->dim[0] > 1 && f.dims[nim->dim[0] - 1] == 1) --nim->dim[0];
  for (int i = 0; i < 7; ++i) nim->dim[i + 1] = f.dims[i];
  nifti_update_dims_from_array(nim);
  nim->datatype = f.datatype;
  nifti_datatype_sizes(f.datatype, &nim->nbyper, &nim->swapsize);
  for (int i = 0; i < 3; ++i) nim->pixdim[i + 1] = f.spacing[i];
  nim->dx = f.spacing[0], nim->dy = f.spacing[1], nim->dz = f.spacing[2];
  std::vector<char> bytes;
  auto append = [&](const auto& h) {
    bytes.assign(reinterpret_cast<const char*>(&h), reinterpret_cast<const char*>(&h) + sizeof h);
  };
  if (version == 2) {
    nifti_2_header h;
    ASSERT_EQ(nifti_convert_nim2n2hdr(nim, &h), 0);
    h.vox_offset = sizeof h + 4;  // data right after the empty extension block
    if (big_endian) nifti_swap_as_nifti2(&h);
    append(h);
  } else {
    nifti_1_header h;
    ASSERT_EQ(nifti_convert_nim2n1hdr(nim, &h), 0);
    h.vox_offset = sizeof h + 4;
    if (big_endian) nifti_swap_as_nifti1(&h);
    append(h);
  }
  bytes.resize(bytes.size() + 4, 0);  // the empty extension block
  if (f.data) {
    size_t n = size_t(nim->nvox) * size_t(nim->nbyper);
    size_t at = bytes.size();
    bytes.insert(bytes.end(), static_cast<const char*>(f.data), static_cast<const char*>(f.data) + n);
    if (big_endian && nim->swapsize > 1) nifti_swap_Nbytes(nim->nvox, nim->swapsize, bytes.data() + at);
  }
  nifti_image_free(nim);
  if (path.size() > 3 && path.compare(path.size() - 3, 3, ".gz") == 0) {
    gzFile gz = gzopen(path.c_str(), "wb");
    ASSERT_NE(gz, nullptr);
    ASSERT_EQ(gzwrite(gz, bytes.data(), unsigned(bytes.size())), int(bytes.size()));
    gzclose(gz);
  } else {
    write_bytes(path, bytes.data(), bytes.size());
  }
}

// Overwrites a field of a written (host-order) header in place.
template <typename T>
void patch(const std::string& path, size_t offset, T value) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(std::streamoff(offset));
  f.write(reinterpret_cast<const char*>(&value), sizeof value);
}
constexpr size_t kPixdim1Offset = 80;  // nifti_1_header.pixdim[1]

void write_nrrd(const std::string& path, int type, const void* data, std::array<size_t, 3> dims,
                std::array<double, 3> spacing, bool gzip = false) {
  Nrrd* n = nrrdNew();
  ASSERT_EQ(nrrdWrap_va(n, const_cast<void*>(data), type, 3u, dims[0], dims[1], dims[2]), 0);
  nrrdAxisInfoSet_va(n, nrrdAxisInfoSpacing, spacing[0], spacing[1], spacing[2]);
  NrrdIoState* nio = nrrdIoStateNew();
  if (gzip) nio->encoding = nrrdEncodingGzip;
  int err = nrrdSave(path.c_str(), n, nio);
  if (err) free(biffGetDone(NRRD));
  nrrdIoStateNix(nio);
  nrrdNix(n);
  ASSERT_EQ(err, 0) << path;
}

// An attached-data NRRD written by hand: header lines, then the data bytes.
void write_nrrd_text(const std::string& path, const std::string& fields, const void* data, size_t bytes) {
  std::string text = "NRRD0004\n" + fields + "\n";
  std::vector<char> all(text.begin(), text.end());
  all.insert(all.end(), static_cast<const char*>(data), static_cast<const char*>(data) + bytes);
  write_bytes(path, all.data(), all.size());
}

// Expects InputError with one line naming `name` and containing `phrase`.
void expect_input_error(const std::string& spec, const std::string& name, const std::string& phrase,
                        const VolumeLoadOptions& options = {}) {
  try {
    Volume v = load_volume(spec, options);
    ADD_FAILURE() << "no error for " << spec << " (got " << v.dims[0] << "x" << v.dims[1] << "x" << v.dims[2] << ")";
  } catch (const InputError& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find(name), std::string::npos) << "message does not name '" << name << "': " << msg;
    EXPECT_NE(msg.find(phrase), std::string::npos) << "message lacks '" << phrase << "': " << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "message is not one line: " << msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception for " << spec << ": " << e.what();
  }
}

// ---- the conversion rule ---------------------------------------------------

TEST(ConvertToVoxel, WindowEndsAndClamp) {
  EXPECT_EQ(convert_to_voxel(10, 10, 20, 255), 0);
  EXPECT_EQ(convert_to_voxel(20, 10, 20, 255), 255);
  EXPECT_EQ(convert_to_voxel(-1e30, 10, 20, 255), 0);
  EXPECT_EQ(convert_to_voxel(1e30, 10, 20, 4095), 4095);
  EXPECT_EQ(convert_to_voxel(15, 10, 20, 4095), 2048);  // 2047.5 rounds away from zero
  EXPECT_EQ(convert_to_voxel(std::nan(""), 0, 1, 255), 0);
}

TEST(ConvertToVoxel, HalvesRoundAwayFromZero) {
  EXPECT_EQ(convert_to_voxel(1, 0, 2, 1), 1);    // 0.5 -> 1
  EXPECT_EQ(convert_to_voxel(5, 0, 8, 4), 3);    // 2.5 -> 3
  EXPECT_EQ(convert_to_voxel(3, 0, 8, 4), 2);    // 1.5 -> 2
  EXPECT_EQ(convert_to_voxel(2.9, 0, 8, 4), 1);  // 1.45 -> 1
}

TEST(ConvertToVoxel, IdentityWindowKeepsEveryInteger) {
  for (uint32_t max : {255u, 4095u, 65535u})
    for (uint32_t x = 0; x <= max; ++x) ASSERT_EQ(convert_to_voxel(x, 0, max, max), x) << max;
}

TEST(ConvertToVoxel, EmptyWindowIsAnInternalError) {
  EXPECT_THROW(convert_to_voxel(1, 2, 2, 255), InternalError);
}

// ---- raw -------------------------------------------------------------------

TEST_F(VolumeFiles, RawByNameUint8OddDims) {
  auto data = pattern<uint8_t>(37 * 53 * 29, 0, 255);
  std::string p = path("head_37x53x29_uint8.raw");
  write_vector(p, data);
  Volume v = load_volume(p);
  EXPECT_EQ(v.dims, (std::array<int, 3>{37, 53, 29}));
  EXPECT_EQ(v.bits, 8);
  EXPECT_EQ(v.source, p);
  EXPECT_EQ(v.source_type, "uint8");
  EXPECT_EQ(v.window, (std::array<double, 2>{0, 255}));
  EXPECT_EQ(v.source_range, (std::array<double, 2>{0, 255}));
  EXPECT_EQ(v.spacing, (std::array<double, 3>{1, 1, 1}));
  ASSERT_EQ(v.voxels.size(), data.size());
  for (size_t i = 0; i < data.size(); ++i) ASSERT_EQ(v.voxels[i], data[i]) << i;
  EXPECT_EQ(v.at(36, 52, 28), data.back());
}

TEST_F(VolumeFiles, RawByNameUint16IsIdentityIn16Bits) {
  auto data = pattern<uint16_t>(5 * 6 * 7, 0, 65535);
  std::string p = path("carp_5x6x7_uint16.raw");
  write_vector(p, data);
  Volume v = load_volume(p);
  EXPECT_EQ(v.bits, 16);
  EXPECT_EQ(v.window, (std::array<double, 2>{0, 65535}));
  EXPECT_TRUE(std::equal(data.begin(), data.end(), v.voxels.begin()));
}

TEST_F(VolumeFiles, RawExplicitBigEndianUint16WithOffset) {
  // Like the Stanford CThead: headerless 16-bit big-endian, dims given.
  auto data = pattern<uint16_t>(9 * 4 * 3, 0, 4000);
  std::string p = path("cthead.bin");
  write_vector(p, to_big_endian(data), 16);
  Volume v = load_volume(p + "?dims=9x4x3&type=uint16&endian=big&offset=16&spacing=1,1,2");
  EXPECT_EQ(v.dims, (std::array<int, 3>{9, 4, 3}));
  EXPECT_EQ(v.bits, 16);
  EXPECT_EQ(v.spacing, (std::array<double, 3>{1, 1, 2}));
  EXPECT_TRUE(std::equal(data.begin(), data.end(), v.voxels.begin()));
}

TEST_F(VolumeFiles, RawNameConventionWithEndianOverride) {
  auto data = pattern<int16_t>(4 * 4 * 4, -300, 300);
  std::string p = path("x_4x4x4_int16.raw");
  write_vector(p, to_big_endian(data));
  Volume v = load_volume(p + "?endian=big");
  EXPECT_EQ(v.source_type, "int16");
  EXPECT_EQ(v.source_range, (std::array<double, 2>{-300, 300}));
}

TEST_F(VolumeFiles, RawLayoutFromOptions) {
  auto data = pattern<int32_t>(3 * 3 * 3, -5, 5);
  std::string p = path("plain.dat");
  write_vector(p, data);
  VolumeLoadOptions o;
  o.raw = RawLayout{{3, 3, 3}, "int32", false, 0};
  o.bits = 16;
  Volume v = load_volume(p + "?bits=8", o);  // the query wins over options
  EXPECT_EQ(v.bits, 8);
  EXPECT_EQ(v.source_type, "int32");
  EXPECT_EQ(v.window, (std::array<double, 2>{-5, 5}));
}

TEST_F(VolumeFiles, Int16UsesDataWindowIn12Bits) {
  std::vector<int16_t> data(2 * 2 * 2, 0);
  data[0] = -1000;
  data[1] = 3000;
  data[2] = 1000;  // midpoint -> 2047.5 -> 2048
  std::string p = path("ct_2x2x2_int16.raw");
  write_vector(p, data);
  Volume v = load_volume(p);
  EXPECT_EQ(v.bits, 12);
  EXPECT_EQ(v.window, (std::array<double, 2>{-1000, 3000}));
  EXPECT_EQ(v.voxels[0], 0);
  EXPECT_EQ(v.voxels[1], 4095);
  EXPECT_EQ(v.voxels[2], 2048);
  EXPECT_EQ(v.voxels[3], convert_to_voxel(0, -1000, 3000, 4095));
}

TEST_F(VolumeFiles, Float32WithExplicitWindowAndBits) {
  std::vector<float> data = {-1.0f, 0.0f, 0.25f, 0.5f, 0.75f, 1.0f, 2.0f, 0.1f};
  std::string p = path("f_2x2x2_float32.raw");
  write_vector(p, data);
  Volume v = load_volume(p + "?window=0,1&bits=8");
  EXPECT_EQ(v.bits, 8);
  EXPECT_EQ(v.source_type, "float32");
  EXPECT_EQ(v.source_range, (std::array<double, 2>{-1, 2}));
  std::vector<uint16_t> want = {0, 0, 64, 128, 191, 255, 255, 26};
  EXPECT_EQ(v.voxels, want);
}

TEST_F(VolumeFiles, Float32AutoIs12BitsOverDataRange) {
  std::vector<float> data = {0.5f, 1.5f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f, 1.0f};
  std::string p = path("f_2x2x2_float32.raw");
  write_vector(p, data);
  Volume v = load_volume(p);
  EXPECT_EQ(v.bits, 12);
  EXPECT_EQ(v.window, (std::array<double, 2>{0.5, 1.5}));
  EXPECT_EQ(v.voxels[0], 0);
  EXPECT_EQ(v.voxels[1], 4095);
  EXPECT_EQ(v.voxels[2], 2048);
}

TEST_F(VolumeFiles, Uint16WithWindowIn12Bits) {
  std::vector<uint16_t> data = {0, 100, 600, 1100, 5000, 65535, 350, 850};
  std::string p = path("u_2x2x2_uint16.raw");
  write_vector(p, data);
  Volume v = load_volume(p + "?bits=12&window=100,1100");
  EXPECT_EQ(v.window, (std::array<double, 2>{100, 1100}));
  std::vector<uint16_t> want = {0, 0, 2048, 4095, 4095, 4095, 1024, 3071};
  EXPECT_EQ(v.voxels, want);
}

TEST_F(VolumeFiles, Uint16In12BitsAutoWindowIsDataRange) {
  std::vector<uint16_t> data = {100, 200, 300, 400, 500, 600, 700, 65000};
  std::string p = path("u_2x2x2_uint16.raw");
  write_vector(p, data);
  Volume v = load_volume(p + "?bits=12");
  EXPECT_EQ(v.window, (std::array<double, 2>{100, 65000}));
  EXPECT_EQ(v.voxels[0], 0);
  EXPECT_EQ(v.voxels[7], 4095);
}

TEST_F(VolumeFiles, Uint8IntoSixteenBitsIsUnchanged) {
  auto data = pattern<uint8_t>(27, 0, 255);
  std::string p = path("u_3x3x3_uint8.raw");
  write_vector(p, data);
  Volume v = load_volume(p + "?bits=16");
  EXPECT_EQ(v.bits, 16);
  EXPECT_EQ(v.window, (std::array<double, 2>{0, 65535}));
  EXPECT_TRUE(std::equal(data.begin(), data.end(), v.voxels.begin()));
}

TEST_F(VolumeFiles, Int8Uses8BitsAndDataWindow) {
  std::vector<int8_t> data = {-128, 127, 0, 0, 0, 0, 0, 0};
  std::string p = path("s_2x2x2_int8.raw");
  write_vector(p, data);
  Volume v = load_volume(p);
  EXPECT_EQ(v.bits, 8);
  EXPECT_EQ(v.window, (std::array<double, 2>{-128, 127}));
  EXPECT_EQ(v.voxels[0], 0);
  EXPECT_EQ(v.voxels[1], 255);
  EXPECT_EQ(v.voxels[2], 128);  // 128/255*255
}

TEST_F(VolumeFiles, ConstantDataGetsAUnitWindow) {
  std::vector<float> data(8, 7.0f);
  std::string p = path("c_2x2x2_float32.raw");
  write_vector(p, data);
  Volume v = load_volume(p);
  EXPECT_EQ(v.window, (std::array<double, 2>{7, 8}));
  EXPECT_EQ(v.source_range, (std::array<double, 2>{7, 7}));
  EXPECT_TRUE(std::all_of(v.voxels.begin(), v.voxels.end(), [](uint16_t x) { return x == 0; }));
}

TEST_F(VolumeFiles, Float64AndUint32Types) {
  std::vector<double> d = {0, 1, 2, 3, 4, 5, 6, 7};
  write_vector(path("d_2x2x2_float64.raw"), d);
  Volume a = load_volume(path("d_2x2x2_float64.raw"));
  EXPECT_EQ(a.source_type, "float64");
  EXPECT_EQ(a.voxels[7], 4095);
  std::vector<uint32_t> u = {0, 10, 20, 30, 40, 50, 60, 70};
  write_vector(path("u_2x2x2_uint32.raw"), u);
  Volume b = load_volume(path("u_2x2x2_uint32.raw"));
  EXPECT_EQ(b.bits, 12);
  EXPECT_EQ(b.window, (std::array<double, 2>{0, 70}));
  EXPECT_EQ(b.voxels[7], 4095);
}

// ---- NIfTI -----------------------------------------------------------------

TEST_F(VolumeFiles, NiftiInt16AnisotropicOddDims) {
  auto data = pattern<int16_t>(37 * 53 * 29, -1024, 3071);
  NiftiFile f;
  f.dims = {37, 53, 29, 1, 1, 1, 1};
  f.datatype = DT_INT16;
  f.data = data.data();
  f.spacing = {0.5, 2.0, 3.0};
  std::string p = path("ct.nii");
  write_nifti(p, f);
  Volume v = load_volume(p);
  EXPECT_EQ(v.dims, (std::array<int, 3>{37, 53, 29}));
  EXPECT_EQ(v.spacing, (std::array<double, 3>{0.5, 2.0, 3.0}));
  EXPECT_EQ(v.bits, 12);
  EXPECT_EQ(v.source_type, "int16");
  EXPECT_EQ(v.window, (std::array<double, 2>{-1024, 3071}));
  for (size_t i = 0; i < data.size(); ++i) ASSERT_EQ(v.voxels[i], convert_to_voxel(data[i], -1024, 3071, 4095));
}

TEST_F(VolumeFiles, NiftiGzUint8) {
  auto data = pattern<uint8_t>(6 * 5 * 4, 3, 200);
  NiftiFile f;
  f.dims = {6, 5, 4, 1, 1, 1, 1};
  f.data = data.data();
  std::string p = path("small.nii.gz");
  write_nifti(p, f);
  Volume v = load_volume(p);
  EXPECT_EQ(v.bits, 8);
  EXPECT_EQ(v.window, (std::array<double, 2>{0, 255}));
  EXPECT_TRUE(std::equal(data.begin(), data.end(), v.voxels.begin()));
}

TEST_F(VolumeFiles, Nifti2Float32) {
  std::vector<float> data(4 * 3 * 2);
  for (size_t i = 0; i < data.size(); ++i) data[i] = float(i) * 0.5f;
  NiftiFile f;
  f.dims = {4, 3, 2, 1, 1, 1, 1};
  f.datatype = DT_FLOAT32;
  f.data = data.data();
  f.spacing = {1.5, 1.5, 4.0};
  for (std::string name : {"v2.nii", "v2.nii.gz"}) {
    std::string p = path(name);
    write_nifti_by_hand(p, f, 2);
    int version = 0;
    free(nifti_read_header(p.c_str(), &version, 0));
    ASSERT_EQ(version, 2) << name;
    Volume v = load_volume(p);
    EXPECT_EQ(v.dims, (std::array<int, 3>{4, 3, 2}));
    EXPECT_EQ(v.spacing, (std::array<double, 3>{1.5, 1.5, 4.0}));
    EXPECT_EQ(v.source_type, "float32");
    EXPECT_EQ(v.window, (std::array<double, 2>{0, 11.5}));
    for (size_t i = 0; i < data.size(); ++i) ASSERT_EQ(v.voxels[i], convert_to_voxel(data[i], 0, 11.5, 4095));
  }
}

TEST_F(VolumeFiles, NiftiBigEndianIsSwapped) {
  auto data = pattern<float>(5 * 4 * 3, -7, 9);
  NiftiFile f;
  f.dims = {5, 4, 3, 1, 1, 1, 1};
  f.datatype = DT_FLOAT32;
  f.data = data.data();
  f.spacing = {0.5, 0.25, 2.0};
  for (int version : {1, 2}) {
    std::string p = path("be" + std::to_string(version) + ".nii");
    write_nifti_by_hand(p, f, version, true);
    unsigned char first = 0;
    std::ifstream(p, std::ios::binary).read(reinterpret_cast<char*>(&first), 1);
    ASSERT_EQ(first, 0) << "sizeof_hdr is not stored big-endian";
    Volume v = load_volume(p);
    EXPECT_EQ(v.dims, (std::array<int, 3>{5, 4, 3}));
    EXPECT_EQ(v.spacing, (std::array<double, 3>{0.5, 0.25, 2.0}));
    EXPECT_EQ(v.source_range, (std::array<double, 2>{-7, 9}));
    for (size_t i = 0; i < data.size(); ++i)
      ASSERT_EQ(v.voxels[i], convert_to_voxel(data[i], -7, 9, 4095)) << "v" << version << " voxel " << i;
  }
}

TEST_F(VolumeFiles, NiftiScalingAppliesBeforeTheWindow) {
  std::vector<uint8_t> data = {0, 1, 2, 3, 4, 5, 6, 10};
  NiftiFile f;
  f.data = data.data();
  f.slope = 2.0;
  f.inter = -5.0;
  std::string p = path("scaled.nii");
  write_nifti(p, f);
  Volume v = load_volume(p);
  // Scaled uint8 is no longer passed through: data window of the scaled values.
  EXPECT_EQ(v.source_range, (std::array<double, 2>{-5, 15}));
  EXPECT_EQ(v.window, (std::array<double, 2>{-5, 15}));
  EXPECT_EQ(v.voxels[0], 0);
  EXPECT_EQ(v.voxels[7], 255);
  EXPECT_EQ(v.voxels[5], convert_to_voxel(5.0, -5, 15, 255));
}

TEST_F(VolumeFiles, NiftiSpacingOverride) {
  NiftiFile f;
  std::string p = path("s.nii");
  write_nifti(p, f);
  Volume v = load_volume(p + "?spacing=0.25,0.5,0.75");
  EXPECT_EQ(v.spacing, (std::array<double, 3>{0.25, 0.5, 0.75}));
  VolumeLoadOptions o;
  o.spacing = std::array<double, 3>{2, 2, 2};
  EXPECT_EQ(load_volume(p, o).spacing, (std::array<double, 3>{2, 2, 2}));
}

TEST(RealVolume, Ch2) {
  const std::string p = "/usr/share/mricron/templates/ch2.nii.gz";
  if (!fs::exists(p)) GTEST_SKIP() << p << " not installed (apt-get install mricron-data)";
  Volume v = load_volume(p);
  EXPECT_EQ(v.dims, (std::array<int, 3>{181, 217, 181}));
  EXPECT_EQ(v.bits, 8);
  EXPECT_EQ(v.source_type, "uint8");
  EXPECT_EQ(v.source_range, (std::array<double, 2>{0, 254}));
  EXPECT_EQ(v.window, (std::array<double, 2>{0, 255}));
  EXPECT_EQ(v.spacing, (std::array<double, 3>{1, 1, 1}));
  EXPECT_EQ(*std::max_element(v.voxels.begin(), v.voxels.end()), 254);
}

// ---- NRRD ------------------------------------------------------------------

TEST_F(VolumeFiles, NrrdAttachedUint16WithSpacings) {
  auto data = pattern<uint16_t>(7 * 5 * 3, 0, 65535);
  std::string p = path("vol.nrrd");
  write_nrrd(p, nrrdTypeUShort, data.data(), {7, 5, 3}, {0.7, 0.8, 2.5});
  Volume v = load_volume(p);
  EXPECT_EQ(v.dims, (std::array<int, 3>{7, 5, 3}));
  EXPECT_EQ(v.spacing, (std::array<double, 3>{0.7, 0.8, 2.5}));
  EXPECT_EQ(v.bits, 16);
  EXPECT_EQ(v.source_type, "uint16");
  EXPECT_TRUE(std::equal(data.begin(), data.end(), v.voxels.begin()));
}

TEST_F(VolumeFiles, NrrdGzipEncoded) {
  auto data = pattern<int32_t>(6 * 7 * 8, -100000, 100000);
  std::string p = path("z.nrrd");
  write_nrrd(p, nrrdTypeInt, data.data(), {6, 7, 8}, {1, 1, 1.4}, true);
  Volume v = load_volume(p);
  EXPECT_EQ(v.source_type, "int32");
  EXPECT_EQ(v.spacing, (std::array<double, 3>{1, 1, 1.4}));
  double lo = *std::min_element(data.begin(), data.end()), hi = *std::max_element(data.begin(), data.end());
  for (size_t i = 0; i < data.size(); ++i) ASSERT_EQ(v.voxels[i], convert_to_voxel(data[i], lo, hi, 4095));
}

TEST_F(VolumeFiles, NrrdFloat32OddDims) {
  std::vector<float> data(37 * 53 * 29);
  for (size_t i = 0; i < data.size(); ++i) data[i] = float(std::sin(double(i)));
  std::string p = path("f.nrrd");
  write_nrrd(p, nrrdTypeFloat, data.data(), {37, 53, 29}, {1, 1, 1});
  Volume v = load_volume(p + "?bits=16");
  EXPECT_EQ(v.dims, (std::array<int, 3>{37, 53, 29}));
  EXPECT_EQ(v.bits, 16);
  double lo = *std::min_element(data.begin(), data.end()), hi = *std::max_element(data.begin(), data.end());
  EXPECT_EQ(v.window, (std::array<double, 2>{lo, hi}));
  for (size_t i = 0; i < data.size(); i += 101) ASSERT_EQ(v.voxels[i], convert_to_voxel(data[i], lo, hi, 65535));
}

TEST_F(VolumeFiles, NhdrDetachedBigEndianWithSpaceDirections) {
  auto data = pattern<int16_t>(4 * 3 * 2, -50, 50);
  write_vector(path("det.raw"), to_big_endian(data));
  std::string p = path("det.nhdr");
  write_text(p,
             "NRRD0004\ntype: short\ndimension: 3\nspace: right-anterior-superior\nsizes: 4 3 2\n"
             "space directions: (0,0.5,0) (2,0,0) (0,0,3)\nencoding: raw\nendian: big\ndata file: det.raw\n");
  Volume v = load_volume(p);
  EXPECT_EQ(v.dims, (std::array<int, 3>{4, 3, 2}));
  EXPECT_DOUBLE_EQ(v.spacing[0], 0.5);
  EXPECT_DOUBLE_EQ(v.spacing[1], 2.0);
  EXPECT_DOUBLE_EQ(v.spacing[2], 3.0);
  EXPECT_EQ(v.source_type, "int16");
  double lo = *std::min_element(data.begin(), data.end()), hi = *std::max_element(data.begin(), data.end());
  for (size_t i = 0; i < data.size(); ++i) ASSERT_EQ(v.voxels[i], convert_to_voxel(data[i], lo, hi, 4095));
}

TEST_F(VolumeFiles, NrrdWithoutSpacingIsOne) {
  std::vector<uint8_t> data(8, 1);
  std::string p = path("nosp.nrrd");
  write_nrrd_text(p, "type: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n", data.data(), data.size());
  EXPECT_EQ(load_volume(p).spacing, (std::array<double, 3>{1, 1, 1}));
}

// ---- builtins ----------------------------------------------------------------

TEST(Builtin, NamesAndHelp) {
  std::vector<std::string> want = {"marschner-lobb", "shepp-logan", "sphere", "shell", "ramp", "constant", "noise"};
  EXPECT_EQ(builtin_names(), want);
  for (const auto& n : want) EXPECT_NE(builtin_help().find("builtin:" + n), std::string::npos) << n;
  EXPECT_TRUE(is_builtin_spec("builtin:sphere"));
  EXPECT_FALSE(is_builtin_spec("sphere.nii"));
}

TEST(Builtin, CommonKeysAndProvenance) {
  Volume v = load_volume("builtin:sphere?dims=9x7x5&bits=12&spacing=1,2,3");
  EXPECT_EQ(v.dims, (std::array<int, 3>{9, 7, 5}));
  EXPECT_EQ(v.bits, 12);
  EXPECT_EQ(v.spacing, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(v.source, "builtin:sphere?dims=9x7x5&bits=12&spacing=1,2,3");
  EXPECT_EQ(v.source_type, "builtin");
  EXPECT_EQ(v.window, (std::array<double, 2>{0, 4095}));
  EXPECT_EQ(load_volume("builtin:sphere").dims, (std::array<int, 3>{41, 41, 41}));
  VolumeLoadOptions o;
  o.bits = 16;
  o.spacing = std::array<double, 3>{0.5, 0.5, 0.5};
  Volume w = make_builtin("sphere?n=5", o);
  EXPECT_EQ(w.bits, 16);
  EXPECT_EQ(w.spacing, (std::array<double, 3>{0.5, 0.5, 0.5}));
}

TEST(Builtin, MarschnerLobb) {
  Volume v = load_volume("builtin:marschner-lobb");  // 41^3, 8 bits
  // Centre: r = 0, z = 0 gives rho = (1 + 2 alpha) / (2 (1 + alpha)) = 0.6.
  EXPECT_EQ(v.at(20, 20, 20), 153);
  // Top face on the axis: z = 1 gives rho = 2 alpha / (2 (1 + alpha)) = 0.2.
  EXPECT_EQ(v.at(20, 20, 40), 51);
  auto [lo, hi] = std::minmax_element(v.voxels.begin(), v.voxels.end());
  EXPECT_LE(*lo, 5);
  EXPECT_GE(*hi, 250);
  EXPECT_EQ(v.source_range, (std::array<double, 2>{double(*lo), double(*hi)}));
  // alpha = 0 leaves only the z term: rho = (1 - sin(pi z / 2)) / 2.
  Volume z = load_volume("builtin:marschner-lobb?alpha=0&n=5");
  EXPECT_EQ(z.at(1, 3, 0), 255);
  EXPECT_EQ(z.at(0, 0, 2), 128);
  EXPECT_EQ(z.at(4, 4, 4), 0);
}

TEST(Builtin, SheppLogan) {
  Volume v = load_volume("builtin:shepp-logan");  // 41^3: voxel i is at -1 + i/20
  EXPECT_EQ(v.at(20, 20, 20), 51);   // brain: 1 - 0.8 = 0.2
  EXPECT_EQ(v.at(20, 38, 20), 255);  // skull at y = 0.9: outer ellipsoid only
  EXPECT_EQ(v.at(24, 20, 20), 0);    // right ventricle at x = 0.2: 0.2 - 0.2
  EXPECT_EQ(v.at(16, 20, 20), 0);    // left ventricle at x = -0.2
  EXPECT_EQ(v.at(0, 0, 0), 0);       // outside the head
  EXPECT_NEAR(v.at(20, 27, 17), 76.5, 0.5);  // ellipsoid 5 at (0, 0.35, -0.15): 0.3 * 255 is a half
}

TEST(Builtin, SphereInsideOutside) {
  Volume v = load_volume("builtin:sphere?n=41&r=0.6");
  EXPECT_EQ(v.at(20, 20, 20), 255);
  EXPECT_EQ(v.at(31, 20, 20), 255);  // x = 0.55
  EXPECT_EQ(v.at(33, 20, 20), 0);    // x = 0.65
  EXPECT_EQ(v.at(0, 0, 0), 0);
  Volume h = load_volume("builtin:sphere?n=41&value=0.5&cx=0.5&r=0.2");
  EXPECT_EQ(h.at(30, 20, 20), 128);  // 127.5 rounds up
  EXPECT_EQ(h.at(20, 20, 20), 0);
}

TEST(Builtin, Shell) {
  Volume v = load_volume("builtin:shell");
  EXPECT_EQ(v.at(20, 20, 20), 0);
  EXPECT_EQ(v.at(30, 20, 20), 255);  // d = 0.5
  EXPECT_EQ(v.at(20, 10, 20), 255);  // d = 0.5
  EXPECT_EQ(v.at(34, 20, 20), 0);    // d = 0.7
  EXPECT_EQ(v.at(26, 20, 20), 0);    // d = 0.3
}

TEST(Builtin, RampIsExactlyLinear) {
  Volume v = load_volume("builtin:ramp?dims=37x53x29");
  for (int k = 0; k < 29; ++k)
    for (int j = 0; j < 53; ++j)
      for (int i = 0; i < 37; ++i) ASSERT_EQ(v.at(i, j, k), i + 2 * j + 3 * k);
  Volume w = load_volume("builtin:ramp?n=10&bits=12&c0=4000&gx=-5&gy=0&gz=-100");
  for (int k = 0; k < 10; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) ASSERT_EQ(w.at(i, j, k), 4000 - 5 * i - 100 * k);
}

TEST(Builtin, Constant) {
  Volume v = load_volume("builtin:constant?n=4&bits=12");
  EXPECT_TRUE(std::all_of(v.voxels.begin(), v.voxels.end(), [](uint16_t x) { return x == 4095; }));
  Volume w = load_volume("builtin:constant?n=4&value=17");
  EXPECT_TRUE(std::all_of(w.voxels.begin(), w.voxels.end(), [](uint16_t x) { return x == 17; }));
}

TEST(Builtin, NoiseIsDeterministic) {
  Volume a = load_volume("builtin:noise?n=16");
  Volume b = load_volume("builtin:noise?n=16&seed=1");
  Volume c = load_volume("builtin:noise?n=16&seed=2");
  EXPECT_EQ(a.voxels, b.voxels);
  EXPECT_NE(a.voxels, c.voxels);
  // splitmix64 from state 1: the top 8 bits of the first four outputs.
  EXPECT_EQ(std::vector<uint16_t>(a.voxels.begin(), a.voxels.begin() + 4), (std::vector<uint16_t>{145, 190, 248, 113}));
  Volume d = load_volume("builtin:noise?n=16&bits=12&seed=7");
  double sum = 0;
  for (uint16_t x : d.voxels) {
    ASSERT_LE(x, 4095);
    sum += x;
  }
  EXPECT_NEAR(sum / double(d.voxels.size()), 2047.5, 60.0);
}

// ---- bad input -------------------------------------------------------------

TEST_F(VolumeFiles, MissingFile) {
  for (std::string name : {"nope.nii", "nope.nii.gz", "nope.nrrd", "nope_2x2x2_uint8.raw"})
    expect_input_error(path(name), name, "not found");
}

TEST_F(VolumeFiles, DirectoryIsNotAVolume) {
  fs::create_directories(path("d.nii"));
  expect_input_error(path("d.nii"), "d.nii", "directory");
}

TEST_F(VolumeFiles, UnreadableFile) {
  std::string p = path("locked_2x2x2_uint8.raw");
  write_vector(p, std::vector<uint8_t>(8));
  fs::permissions(p, fs::perms::none);
  if (std::ifstream(p).good()) GTEST_SKIP() << "running with privileges that ignore file permissions";
  expect_input_error(p, "locked_2x2x2_uint8.raw", "permission denied");
}

TEST_F(VolumeFiles, GarbageHeaders) {
  write_text(path("junk.nii"), std::string(400, 'x'));
  expect_input_error(path("junk.nii"), "junk.nii", "not a readable NIfTI");
  write_text(path("junk.nrrd"), "this is not a nrrd\n");
  expect_input_error(path("junk.nrrd"), "junk.nrrd", "not a readable NRRD");
  write_text(path("empty.nii.gz"), "");
  expect_input_error(path("empty.nii.gz"), "empty.nii.gz", "not a readable NIfTI");
}

TEST_F(VolumeFiles, TruncatedNifti) {
  auto data = pattern<int16_t>(8 * 8 * 8, -30000, 30000);
  NiftiFile f;
  f.dims = {8, 8, 8, 1, 1, 1, 1};
  f.datatype = DT_INT16;
  f.data = data.data();
  std::string p = path("cut.nii");
  write_nifti(p, f);
  fs::resize_file(p, fs::file_size(p) - 100);
  expect_input_error(p, "cut.nii", "truncated");
  std::string gz = path("cut.nii.gz");
  write_nifti(gz, f);
  fs::resize_file(gz, fs::file_size(gz) / 2);
  expect_input_error(gz, "cut.nii.gz", "truncated");
}

TEST_F(VolumeFiles, TruncatedNrrd) {
  std::vector<uint16_t> data(10);
  std::string p = path("cut.nrrd");
  write_nrrd_text(p, "type: ushort\ndimension: 3\nsizes: 4 4 4\nencoding: raw\nendian: little\n", data.data(),
                  data.size() * 2);
  expect_input_error(p, "cut.nrrd", "truncated");
  write_text(path("nodata.nhdr"), "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: gone.raw\n");
  expect_input_error(path("nodata.nhdr"), "nodata.nhdr", "gone.raw");
}

TEST_F(VolumeFiles, RawSizeMustMatchExactly) {
  std::string p = path("bonsai_4x4x4_uint16.raw");
  write_vector(p, std::vector<uint16_t>(60));
  expect_input_error(p, "bonsai_4x4x4_uint16.raw", "expected 128 bytes");
  expect_input_error(p, "bonsai_4x4x4_uint16.raw", "file has 120 bytes");
  write_vector(p, std::vector<uint16_t>(65));
  expect_input_error(p, "bonsai_4x4x4_uint16.raw", "file has 130 bytes");
  write_vector(p, std::vector<uint16_t>(64));
  expect_input_error(p + "?offset=4", "bonsai_4x4x4_uint16.raw", "expected 132 bytes");
}

TEST_F(VolumeFiles, BadDims) {
  std::string p = path("d.bin");
  write_vector(p, std::vector<uint8_t>(64));
  expect_input_error(p + "?dims=0x4x4", "d.bin", "zero or negative dims");
  write_vector(path("v_0x4x4_uint8.raw"), std::vector<uint8_t>(1));
  expect_input_error(path("v_0x4x4_uint8.raw"), "v_0x4x4_uint8.raw", "zero or negative dims 0x4x4");
  expect_input_error(p + "?dims=4x-4x4", "d.bin", "zero or negative dims");
  expect_input_error(p + "?dims=64x1x1", "d.bin", "not 3D");
  expect_input_error(p + "?dims=4x4", "d.bin", "not WxHxD");
  expect_input_error(p + "?dims=3000000000x2x2", "d.bin", "exceed 2147483647");
  expect_input_error(p + "?type=uint16", "d.bin", "needs dims=");
  // niftilib's own writer would not store such dims: patch them in.
  NiftiFile f;
  f.dims = {4, 4, 4, 1, 1, 1, 1};
  write_nifti_by_hand(path("zero.nii"), f, 1);
  patch(path("zero.nii"), 42, int16_t(0));  // nifti_1_header.dim[1]
  expect_input_error(path("zero.nii"), "zero.nii", "zero or negative dims 0x4x4");
  write_nifti_by_hand(path("neg.nii"), f, 2);
  patch(path("neg.nii"), 32, int64_t(-4));  // nifti_2_header.dim[2]
  expect_input_error(path("neg.nii"), "neg.nii", "zero or negative dims 4x-4x4");
  write_text(path("zero.nrrd"), "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 0 2 2\nencoding: raw\n\n");
  expect_input_error(path("zero.nrrd"), "zero.nrrd", "NRRD");
  expect_input_error("builtin:sphere?n=1", "builtin:sphere", "not 3D");
  expect_input_error("builtin:sphere?n=0", "builtin:sphere", "zero or negative dims");
}

TEST_F(VolumeFiles, HugeDimsRefusedBeforeReading) {
  std::string p = path("tiny.bin");
  write_vector(p, std::vector<uint8_t>(8));
  // 2^31-1 cubed overflows 64 bits: checked, not wrapped.
  expect_input_error(p + "?dims=2147483647x2147483647x2147483647", "tiny.bin", "more than 2^64");
  expect_input_error(p + "?dims=100000x100000x100000", "tiny.bin", "over the limit of 268435456 bytes");
  NiftiFile huge;
  huge.dims = {32767, 32767, 32767, 1, 1, 1, 1};
  write_nifti_by_hand(path("huge.nii"), huge, 1);
  expect_input_error(path("huge.nii"), "huge.nii", "need 105543452884989 bytes to load");
  NiftiFile wide;
  wide.dims = {3000000000, 2, 2, 1, 1, 1, 1};
  write_nifti_by_hand(path("wide.nii"), wide, 2);
  expect_input_error(path("wide.nii"), "wide.nii", "exceed 2147483647");
  write_text(path("huge.nrrd"), "NRRD0004\ntype: float\ndimension: 3\nsizes: 100000 100000 100000\nencoding: raw\nendian: little\n\n");
  expect_input_error(path("huge.nrrd"), "huge.nrrd", "over the limit");
}

TEST_F(VolumeFiles, MaxBytesLimitNamesBothNumbers) {
  std::string p = path("m_8x8x8_uint8.raw");
  write_vector(p, std::vector<uint8_t>(512));
  VolumeLoadOptions o;
  o.max_bytes = 1000;
  // 512 voxels: 1024 bytes of voxels and the file's 512 one-byte samples.
  expect_input_error(p, "m_8x8x8_uint8.raw",
                     "need 1536 bytes to load (2-byte voxels and the file's 1-byte samples), over the limit of 1000 bytes",
                     o);
  o.max_bytes = 1535;
  expect_input_error(p, "m_8x8x8_uint8.raw", "over the limit of 1535 bytes", o);
  o.max_bytes = 1536;
  EXPECT_NO_THROW(load_volume(p, o));
  // A built-in signal is computed straight into voxels: its limit is the voxels'.
  o.max_bytes = 1023;
  expect_input_error("builtin:sphere?n=8", "builtin:sphere", "need 1024 bytes of voxels, over the limit of 1023", o);
  o.max_bytes = 1024;
  EXPECT_NO_THROW(load_volume("builtin:sphere?n=8", o));
  NiftiFile f;
  f.dims = {8, 8, 8, 1, 1, 1, 1};
  write_nifti(path("m.nii"), f);
  o.max_bytes = 1000;
  expect_input_error(path("m.nii"), "m.nii", "over the limit of 1000", o);
  std::vector<uint8_t> d(512);
  write_nrrd(path("m.nrrd"), nrrdTypeUChar, d.data(), {8, 8, 8}, {1, 1, 1});
  expect_input_error(path("m.nrrd"), "m.nrrd", "over the limit of 1000", o);
  expect_input_error("builtin:noise?n=8", "builtin:noise", "over the limit of 1000", o);
}

TEST_F(VolumeFiles, NonThreeDimensionalNifti) {
  NiftiFile f4;
  f4.dims = {4, 4, 4, 2, 1, 1, 1};
  write_nifti(path("fmri.nii"), f4);
  expect_input_error(path("fmri.nii"), "fmri.nii", "4D");
  NiftiFile f2;
  f2.dims = {16, 16, 1, 1, 1, 1, 1};
  write_nifti(path("slice.nii.gz"), f2);
  expect_input_error(path("slice.nii.gz"), "slice.nii.gz", "not 3D");
}

TEST_F(VolumeFiles, NonThreeDimensionalNrrd) {
  std::vector<uint8_t> d(64);
  write_nrrd_text(path("img.nrrd"), "type: uchar\ndimension: 2\nsizes: 8 8\nencoding: raw\n", d.data(), d.size());
  expect_input_error(path("img.nrrd"), "img.nrrd", "dimension 2");
  write_nrrd_text(path("t.nrrd"), "type: uchar\ndimension: 4\nsizes: 2 2 2 8\nencoding: raw\n", d.data(), d.size());
  expect_input_error(path("t.nrrd"), "t.nrrd", "dimension 4");
  write_nrrd_text(path("rgb.nrrd"), "type: uchar\ndimension: 3\nsizes: 3 4 4\nkinds: RGB-color domain domain\nencoding: raw\n",
                  d.data(), 48);
  expect_input_error(path("rgb.nrrd"), "rgb.nrrd", "not spatial");
}

TEST_F(VolumeFiles, UnsupportedTypes) {
  for (int dt : {DT_COMPLEX64, DT_RGB24, DT_INT64, DT_UINT64, DT_RGBA32}) {
    NiftiFile f;
    f.datatype = dt;
    // Built in steps: GCC 12 gives a false -Wrestrict on "t" + std::string.
    std::string name = std::to_string(dt);
    name.insert(0, 1, 't');
    name += ".nii";
    write_nifti(path(name), f);
    expect_input_error(path(name), name, "unsupported NIfTI data type");
  }
  std::vector<int64_t> d(8);
  write_nrrd_text(path("l.nrrd"), "type: int64\ndimension: 3\nsizes: 2 2 2\nencoding: raw\nendian: little\n", d.data(), 64);
  expect_input_error(path("l.nrrd"), "l.nrrd", "unsupported NRRD type");
  write_vector(path("x.bin"), d);
  expect_input_error(path("x.bin") + "?dims=2x2x2&type=int64", "x.bin", "type=int64 is not one of");
}

TEST_F(VolumeFiles, NonFiniteValues) {
  std::vector<float> data(4 * 4 * 4, 1.0f);
  data[5] = std::numeric_limits<float>::quiet_NaN();
  data[40] = std::numeric_limits<float>::infinity();
  write_vector(path("n_4x4x4_float32.raw"), data);
  expect_input_error(path("n_4x4x4_float32.raw"), "n_4x4x4_float32.raw", "2 non-finite value(s)");
  expect_input_error(path("n_4x4x4_float32.raw"), "n_4x4x4_float32.raw", "first at voxel 5 (x=1, y=1, z=0)");
  NiftiFile f;
  f.dims = {4, 4, 4, 1, 1, 1, 1};
  f.datatype = DT_FLOAT32;
  f.data = data.data();
  write_nifti(path("n.nii"), f);
  expect_input_error(path("n.nii"), "n.nii", "non-finite");
  std::vector<double> dd(8, 0.0);
  dd[7] = -std::numeric_limits<double>::infinity();
  write_nrrd(path("n.nrrd"), nrrdTypeDouble, dd.data(), {2, 2, 2}, {1, 1, 1});
  expect_input_error(path("n.nrrd"), "n.nrrd", "1 non-finite value(s)");
}

TEST_F(VolumeFiles, BadSpacingInFile) {
  NiftiFile f;
  std::string p = path("negsp.nii");
  write_nifti(p, f);
  patch(p, kPixdim1Offset, -1.5f);
  expect_input_error(p, "negsp.nii", "spacing along x in the file is -1.5");
  EXPECT_EQ(load_volume(p + "?spacing=1,1,1").spacing, (std::array<double, 3>{1, 1, 1}));
  std::vector<uint8_t> d(8);
  write_nrrd_text(path("sp.nrrd"), "type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 0 1\nencoding: raw\n", d.data(), 8);
  expect_input_error(path("sp.nrrd"), "sp.nrrd", "spacing (0) invalid");
  write_nrrd_text(path("sp2.nrrd"), "type: uchar\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 -2\nencoding: raw\n", d.data(), 8);
  expect_input_error(path("sp2.nrrd"), "sp2.nrrd", "spacing along z in the file is -2");
  EXPECT_EQ(load_volume(path("sp2.nrrd") + "?spacing=3,3,3").spacing, (std::array<double, 3>{3, 3, 3}));
}

TEST_F(VolumeFiles, BadQueries) {
  std::string p = path("q_2x2x2_uint8.raw");
  write_vector(p, std::vector<uint8_t>(8));
  expect_input_error(p + "?colour=red", "q_2x2x2_uint8.raw", "unknown query key 'colour'");
  expect_input_error(p + "?bits=10", "q_2x2x2_uint8.raw", "bits=10 is not 8, 12 or 16");
  expect_input_error(p + "?window=5,1", "q_2x2x2_uint8.raw", "needs finite lo < hi");
  expect_input_error(p + "?window=1", "q_2x2x2_uint8.raw", "is not lo,hi");
  expect_input_error(p + "?spacing=0,1,1", "q_2x2x2_uint8.raw", "must be positive and finite");
  expect_input_error(p + "?spacing=1,nan,1", "q_2x2x2_uint8.raw", "not a finite number");
  expect_input_error(p + "?endian=middle", "q_2x2x2_uint8.raw", "endian=middle");
  expect_input_error(p + "?offset=-1", "q_2x2x2_uint8.raw", "offset=-1 is negative");
  expect_input_error(p + "?bits", "q_2x2x2_uint8.raw", "not key=value");
  expect_input_error(p + "?bits=8&bits=16", "q_2x2x2_uint8.raw", "given twice");
  VolumeLoadOptions o;
  o.bits = 7;
  expect_input_error(p, "q_2x2x2_uint8.raw", "bits=7", o);
  NiftiFile f;
  write_nifti(path("q.nii"), f);
  expect_input_error(path("q.nii") + "?dims=2x2x2", "q.nii", "applies only to headerless raw");
}

TEST_F(VolumeFiles, UnknownFormats) {
  write_vector(path("plain.raw"), std::vector<uint8_t>(8));
  expect_input_error(path("plain.raw"), "plain.raw", "needs its layout");
  write_vector(path("scan.img"), std::vector<uint8_t>(8));
  expect_input_error(path("scan.img"), "scan.img", "unknown volume format");
  EXPECT_EQ(load_volume(path("scan.img") + "?dims=2x2x2").dims, (std::array<int, 3>{2, 2, 2}));
}

TEST(BuiltinErrors, NamesKeysAndValues) {
  expect_input_error("builtin:cube", "builtin:cube", "valid: marschner-lobb shepp-logan sphere shell ramp constant noise");
  expect_input_error("builtin:sphere?radius=2", "builtin:sphere", "unknown key 'radius' for builtin sphere (valid: n dims bits spacing value r cx cy cz)");
  expect_input_error("builtin:sphere?n=4&dims=4x4x4", "builtin:sphere", "not both");
  expect_input_error("builtin:sphere?bits=9", "builtin:sphere", "bits=9");
  expect_input_error("builtin:sphere?r=-1", "builtin:sphere", "r must be >= 0");
  expect_input_error("builtin:sphere?r=big", "builtin:sphere", "r=big is not a finite number");
  expect_input_error("builtin:shell?r0=0.7&r1=0.5", "builtin:shell", "0 <= r0 <= r1");
  expect_input_error("builtin:ramp?n=64", "builtin:ramp", "spans [0, 378], outside [0, 255]");
  expect_input_error("builtin:ramp?c0=-1", "builtin:ramp", "c0=-1");
  expect_input_error("builtin:ramp?gx=1.5", "builtin:ramp", "gx=1.5 is not an integer");
  expect_input_error("builtin:constant?value=256", "builtin:constant", "value=256 is outside [0, 255]");
  expect_input_error("builtin:noise?seed=-3", "builtin:noise", "seed must be >= 0");
  expect_input_error("builtin:marschner-lobb?alpha=-1", "builtin:marschner-lobb", "alpha must be >= 0");
}

}  // namespace

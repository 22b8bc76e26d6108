// NIfTI-1 and NIfTI-2 (.nii, .nii.gz) through niftilib's nifti2 API, which
// reads both versions. The header is read and validated first so that a bad
// or huge file is refused before its data is allocated; the data is then read
// through niftilib's znz layer (see read_data for why not nifti_image_load).
#include <nifti2_io.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <vector>

#include "golden/input/memory_error.h"
#include "golden/input/stderr_capture.h"
#include "golden/volumes/volume_readers.h"

namespace vpsim::detail {
namespace {

struct NiftiFree {
  void operator()(nifti_image* nim) const { nifti_image_free(nim); }
};
using NiftiPtr = std::unique_ptr<nifti_image, NiftiFree>;

std::optional<SampleType> sample_type(int datatype) {
  switch (datatype) {
    case DT_UINT8: return SampleType::u8;
    case DT_INT8: return SampleType::i8;
    case DT_UINT16: return SampleType::u16;
    case DT_INT16: return SampleType::i16;
    case DT_UINT32: return SampleType::u32;
    case DT_INT32: return SampleType::i32;
    case DT_FLOAT32: return SampleType::f32;
    case DT_FLOAT64: return SampleType::f64;
    default: return std::nullopt;
  }
}

// Reads the header as stored, in host byte order; nullopt if it is not one.
template <typename Header>
std::optional<Header> host_order(const void* raw, int expected_size, void (*swap)(Header*)) {
  Header h;
  std::memcpy(&h, raw, sizeof h);
  if (h.sizeof_hdr == expected_size) return h;
  swap(&h);
  if (h.sizeof_hdr == expected_size) return h;
  return std::nullopt;
}

// What vpsim reads from the stored header itself, before niftilib sees the
// file: the dims exactly as stored (nifti_image_read would turn zero or
// negative dims into 1, printing to stderr), the data type (niftilib prints
// "bad datatype" for an unknown one), the spacing (niftilib turns an
// infinite pixdim into 1) and vox_offset.
struct StoredHeader {
  std::array<int64_t, 8> dim{};
  int datatype = 0;
  std::array<double, 3> pixdim{};
  double vox_offset = 0;
  double header_bytes = 0;
  bool single_file = false;  // magic n+1 / n+2: the data follows the header in the same file
};

template <typename Header>
void copy_header(const Header& h, double header_bytes, const char* single_magic, StoredHeader& out) {
  std::copy(h.dim, h.dim + 8, out.dim.begin());
  out.datatype = h.datatype;
  for (int i = 0; i < 3; ++i) out.pixdim[size_t(i)] = double(h.pixdim[i + 1]);
  out.vox_offset = double(h.vox_offset);
  out.header_bytes = header_bytes;
  out.single_file = std::strncmp(h.magic, single_magic, 3) == 0;
}

// Reads and checks the stored header. vox_offset: a single file's data
// cannot start inside its header (a vox_offset of 0 would read the header as
// data), and niftilib allocates an extension as large as the file claims, up
// to vox_offset (fuzz_nifti found a 1.19 GB malloc), so the room for
// extensions is held to the memory budget before niftilib reads them.
StoredHeader stored_header(const std::string& spec, const std::string& path, uint64_t max_bytes) {
  int version = 0;
  StderrCapture quiet;  // niftilib reports a bad header on stderr; ours is the message
  void* raw = nifti_read_header(path.c_str(), &version, 0);
  quiet.finish();
  StoredHeader out;
  bool ok = false;
  if (raw && version == 2) {
    auto h = host_order<nifti_2_header>(raw, 540, nifti_swap_as_nifti2);
    if ((ok = h.has_value())) copy_header(*h, 540, "n+2", out);
  } else if (raw) {
    auto h = host_order<nifti_1_header>(raw, 348, nifti_swap_as_nifti1);
    if ((ok = h.has_value())) copy_header(*h, 348, "n+1", out);
  }
  std::free(raw);
  if (!ok) fail_volume(spec, "not a readable NIfTI-1/NIfTI-2 file (bad or missing header)");
  const double off = out.vox_offset;
  if (!std::isfinite(off) || off < 0)
    fail_volume(spec, "bad NIfTI header: vox_offset = " + std::to_string(off) +
                          " is not a byte offset (it must be a finite number, at least the header size)");
  if (out.single_file && off < out.header_bytes)
    fail_volume(spec, "bad NIfTI header: vox_offset = " + std::to_string(off) + " starts the data inside the " +
                          std::to_string(int(out.header_bytes)) + "-byte header of a single .nii file");
  if (off - out.header_bytes > double(max_bytes))
    fail_volume(spec, "bad NIfTI header: vox_offset = " + std::to_string(off) +
                          " (the extensions before the data would exceed the memory budget of " +
                          std::to_string(max_bytes) + " bytes)");
  if (!sample_type(out.datatype)) {
    const std::string name = nifti_datatype_string(out.datatype);  // "**ILLEGAL**" for no NIfTI type
    fail_volume(spec, "unsupported NIfTI data type " + std::to_string(out.datatype) + " (" +
                          (name.rfind("**", 0) == 0 ? std::string("not a NIfTI data type") : name) +
                          "; supported: uint8 int8 uint16 int16 uint32 int32 float32 float64)");
  }
  return out;
}

// Checks dimensionality and the limit from the stored header; returns x, y, z.
std::array<int, 3> check_stored_dims(const std::string& spec, const std::array<int64_t, 8>& dim, int datatype,
                                     uint64_t max_bytes) {
  const int64_t ndim = dim[0];
  if (ndim < 1 || ndim > 7) fail_volume(spec, "bad NIfTI header: dim[0] = " + std::to_string(ndim));
  // dim[4..7] are time and further dimensions: a volume has them all 1.
  for (int i = 4; i <= ndim; ++i)
    if (dim[i] > 1)
      fail_volume(spec, "NIfTI image is " + std::to_string(ndim) + "D (dim[" + std::to_string(i) + "] = " +
                            std::to_string(dim[i]) + "); only single 3D volumes are supported");
  return check_dims(spec, {dim[1], ndim >= 2 ? dim[2] : 1, ndim >= 3 ? dim[3] : 1}, max_bytes,
                    unsigned(type_size(*sample_type(datatype))));
}

// Deflate expands at most 1032 to 1: a gzip file claiming more data than
// that is truncated, and is refused before anything is decompressed.
constexpr uint64_t kMaxDeflateRatio = 1032;

// niftilib's nifti_image_load silently replaces NaN and Inf floats with 0,
// which would hide bad data from our check; so the data is read here through
// niftilib's znz layer (plain or gzip) and swapped with its helper.
std::vector<unsigned char> read_data(const std::string& spec, const nifti_image& nim, const std::array<int, 3>& dims) {
  const size_t count = size_t(dims[0]) * size_t(dims[1]) * size_t(dims[2]);  // bounded by check_dims
  if (nim.nvox != int64_t(count) || !nim.iname) fail_volume(spec, "inconsistent NIfTI header (voxel count)");
  const size_t bytes = count * size_t(nim.nbyper);
  const bool gz = nifti_is_gzfile(nim.iname);
  std::error_code ec;
  const uint64_t file_bytes = std::filesystem::file_size(nim.iname, ec);
  if (gz && !ec && checked_mul(file_bytes, kMaxDeflateRatio).value_or(UINT64_MAX) < bytes)
    fail_volume(spec, "NIfTI data truncated: " + std::to_string(bytes) + " bytes of " +
                          type_name(*sample_type(nim.datatype)) + " data cannot come from a " +
                          std::to_string(file_bytes) + "-byte gzip file (deflate expands at most " +
                          std::to_string(kMaxDeflateRatio) + " to 1)");
  std::vector<unsigned char> data =
      allocating("the " + std::to_string(bytes) + "-byte NIfTI data", bytes, [&] { return std::vector<unsigned char>(bytes); });
  znzFile fp = znzopen(nim.iname, "rb", gz);
  if (znz_isnull(fp)) fail_volume(spec, std::string("cannot open NIfTI data file '") + nim.iname + "'");
  size_t got = 0;
  if (znzseek(fp, znz_off_t(nim.iname_offset), SEEK_SET) >= 0) got = znzread(data.data(), 1, bytes, fp);
  znzclose(fp);
  if (got != bytes)
    fail_volume(spec, "NIfTI data truncated or unreadable: read " + std::to_string(got) + " of " +
                          std::to_string(bytes) + " bytes of " + nifti_datatype_string(nim.datatype) + " data");
  if (nim.swapsize > 1 && nim.byteorder != nifti_short_order())
    nifti_swap_Nbytes(nim.nvox, nim.swapsize, data.data());
  return data;
}

}  // namespace

Volume read_nifti(const std::string& spec, const std::string& path, const VolumeLoadOptions& options) {
  nifti_set_debug_level(0);  // errors are reported by us, in one line
  nifti_set_allow_upper_fext(1);
  const StoredHeader header = stored_header(spec, path, options.max_bytes);
  std::array<int, 3> dims = check_stored_dims(spec, header.dim, header.datatype, options.max_bytes);
  StderrCapture quiet;
  NiftiPtr nim(nifti_image_read(path.c_str(), 0));
  const std::string said = quiet.finish();
  if (!nim)
    fail_volume(spec, "not a readable NIfTI-1/NIfTI-2 file (bad header" + (said.empty() ? "" : ": niftilib: " + said) + ")");
  if (!sample_type(nim->datatype))
    fail_volume(spec, std::string("unsupported NIfTI data type ") + nifti_datatype_string(nim->datatype) +
                          " (supported: uint8 int8 uint16 int16 uint32 int32 float32 float64)");

  std::vector<unsigned char> data = read_data(spec, *nim, dims);
  Samples samples{*sample_type(nim->datatype), data.data()};
  // NIfTI: scl_slope == 0 (or not finite) means "no scaling".
  if (std::isfinite(nim->scl_slope) && nim->scl_slope != 0.0) {
    samples.slope = nim->scl_slope;
    samples.inter = std::isfinite(nim->scl_inter) ? nim->scl_inter : 0.0;
  }
  // The spacing as stored: 0 is "not given" (1 mm); anything else, NaN and
  // infinity included, is checked like every file's spacing (niftilib would
  // turn NaN and infinity into 1, while refusing nothing).
  FileSpacing spacing;
  for (size_t i = 0; i < 3; ++i)
    if (header.pixdim[i] != 0.0) spacing[i] = header.pixdim[i];
  return make_volume(spec, dims, samples, spacing, options);
}

}  // namespace vpsim::detail

// A plain NIfTI-1 single-file header for tests that write hostile files
// field by field: 3D, unit pixdims, data at byte 352 after an empty
// extension block.
#pragma once

#include <nifti1_io.h>

#include <array>
#include <cstring>

namespace vpsim::test {

inline nifti_1_header plain_nifti1_header(std::array<int, 3> dims, int datatype, int bitpix) {
  nifti_1_header h;
  std::memset(&h, 0, sizeof h);
  h.sizeof_hdr = 348;
  h.dim[0] = 3;
  for (int i = 0; i < 3; ++i) h.dim[i + 1] = short(dims[size_t(i)]);
  for (int i = 4; i < 8; ++i) h.dim[i] = 1;
  h.datatype = short(datatype);
  h.bitpix = short(bitpix);
  for (float& p : h.pixdim) p = 1;
  h.vox_offset = 352;
  std::memcpy(h.magic, "n+1", 4);
  return h;
}

}  // namespace vpsim::test

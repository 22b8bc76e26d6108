// The frame set-up: everything a driver computes from the scene and loads into
// the chip before a frame, and everything the golden needs beyond the voxels.
// Geometry is in fixed point (arith::kFracBits) so that incremental hardware
// address generation and the golden's direct evaluation agree exactly.
//
// Shear-warp terms (docs/architecture.md has the picture):
//   object axes x, y, z  ->  permuted axes i, j, k with k the principal axis;
//   slice index t = k, or Nk-1-k when `flip_k` (so t grows along every ray);
//   sample planes p = 0 .. planes-1 at t = p / S (S = supersampling);
//   ray (u, v) of the base plane meets plane p at fixed-point position
//     pos_i = u * kOne - offset_i(p),  pos_j = v * kOne - offset_j(p),
//     pos_k = p * kOne / S,
//   with offset_a(p) = offset_c[a] + p * offset_d[a] (the same for every ray:
//   the ray template translated in the base plane).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "golden/arith/arith.h"
#include "golden/arith/number_format.h"
#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"

namespace vpsim {

struct Affine2 {
  // x' = m[0] x + m[1] y + m[2];  y' = m[3] x + m[4] y + m[5]
  std::array<double, 6> m{1, 0, 0, 0, 1, 0};
  std::array<double, 2> apply(double x, double y) const {
    return {m[0] * x + m[1] * y + m[2], m[3] * x + m[4] * y + m[5]};
  }
  Affine2 inverse() const;
};

struct FrameSetup {
  // --- geometry ---
  std::array<int, 3> perm{0, 1, 2};  // perm[a]: object axis of permuted axis a (i, j, k)
  bool flip_k = false;
  std::array<int, 3> pdims{0, 0, 0};  // Ni, Nj, Nk
  int supersampling = 1;
  int planes = 0;                      // (Nk-1)*S + 1; Nk for nearest
  std::array<int64_t, 2> offset_c{0, 0}, offset_d{0, 0};
  int base_width = 0, base_height = 0;
  // Voxel (i, j, t) of the permuted volume is voxels[vox_base + i*vox_stride[0]
  // + j*vox_stride[1] + t*vox_stride[2]] of the object-order array.
  int64_t vox_base = 0;
  std::array<int64_t, 3> vox_stride{0, 0, 0};
  Interpolation interpolation = Interpolation::Trilinear;
  GradientEstimator gradient = GradientEstimator::SampleGrid;
  double sample_spacing_mm = 1;  // Δ: distance between consecutive planes along a ray

  int64_t offset(int axis, int plane) const { return offset_c[axis] + int64_t(plane) * offset_d[axis]; }
  int slice_of(int plane) const { return plane / supersampling; }
  int64_t frac_k(int plane) const { return int64_t(plane % supersampling) * (arith::kOne / supersampling); }
  int64_t pos_k(int plane) const { return int64_t(plane) * (arith::kOne / supersampling); }
  int64_t voxel_index(int i, int j, int t) const {
    return vox_base + int64_t(i) * vox_stride[0] + int64_t(j) * vox_stride[1] + int64_t(t) * vox_stride[2];
  }

  // --- number formats of the datapath (golden/arith/number_format.h): the
  // hardware config's, loaded with the rest; binary32 everywhere by default ---
  arith::Formats formats;

  // --- classification ---
  ClassifyOrder order = ClassifyOrder::Post;
  std::vector<arith::Rgba> table;  // associated colour, opacity-corrected
  float table_scale = 1;           // voxel value -> fractional table index
  std::vector<arith::Rgba> preint_table;  // preint_size^2, [back][front]
  int preint_size = 0;
  float preint_scale = 1;
  GmMode gm_mode = GmMode::Off;
  bool gm_opacity = false, gm_diffuse = false, gm_specular = false;
  float gm_threshold = 0;          // raw value units per mm
  std::vector<float> gm_table;     // factor over |∇| in raw units per mm
  float gm_scale = 1;

  // --- shading (permuted physical frame) ---
  bool shading = false;
  // The permuted physical frame has +k along increasing t (so a flip of k is
  // absorbed into the frame, and spacings stay positive).
  arith::Vec3f inv_spacing{1, 1, 1};  // 1 / spacing of axes i, j, k (mm^-1)
  arith::Vec3f view_vector{0, 0, 1};  // unit, toward the viewer
  std::vector<arith::ShadingLight> lights;
  arith::Material material;

  // --- compositing ---
  CompositeMode mode = CompositeMode::FrontToBack;
  float lmip_threshold = 0;     // raw voxel units
  float early_termination = 0;  // 0 = off
  float value_to_unit = 1;      // 1 / max voxel value, for the MIP-family output

  // --- crop (permuted fixed-point coordinates) ---
  bool crop = false;
  unsigned crop_mask = 0x7ffffff;  // bit (di + 3 dj + 9 dk) over permuted digits
  std::array<int64_t, 3> crop_lo{0, 0, 0}, crop_hi{0, 0, 0};

  // --- clip planes ---
  std::vector<arith::ClipRegisters> clips;

  // --- warp to the final image ---
  Affine2 base_to_image;  // base-plane pixel (u, v) -> final-image pixel (x, y)
  int image_width = 0, image_height = 0;
  std::array<float, 3> background{0, 0, 0};

  // Object-space (x, y, z) voxel coordinates of a fixed-point permuted position.
  std::array<double, 3> object_position(int64_t pi, int64_t pj, int64_t pk) const;
};

// The ray template of one sample plane: shared by every ray of the plane.
// Sample-grid column i = u + shift_i carries ray u.
struct PlaneGeometry {
  int plane = 0, t = 0;
  int shift_i = 0, shift_j = 0;   // ray u samples voxel column u + shift_i
  int64_t frac_i = 0, frac_j = 0;  // fixed-point fraction beyond that column
  float wi = 0, wj = 0, wk = 0;
  int u_lo = 0, u_hi = -1, v_lo = 0, v_hi = -1;  // rays with a sample inside (inclusive)
  int64_t pos_k = 0;
  int64_t pos_i(int u) const { return int64_t(u + shift_i) * arith::kOne + frac_i; }
  int64_t pos_j(int v) const { return int64_t(v + shift_j) * arith::kOne + frac_j; }
};
PlaneGeometry plane_geometry(const FrameSetup& frame, int plane);

// The scene's volume (volume.source) with the scene's conversion options
// (bits, window, spacing) and memory limit (max_mib). Throws InputError.
Volume load_scene_volume(const Scene& scene);

// The driver: derives the frame set-up from a validated scene and a volume.
// Throws InputError for combinations the renderer does not support.
// `formats`: the datapath's number formats (the tables are stored in them);
// ConfigError-free: a format too narrow for the volume is the hardware
// config's error (hw::check_formats), not the frame's.
FrameSetup make_frame(const Scene& scene, const Volume& volume, const arith::Formats& formats = {});

// The view basis in object physical space (shared with the image-order
// reference so that both project onto the same image): unit vectors.
struct ViewBasis {
  Vec3d forward;  // eye toward the volume
  Vec3d right, up;
};
ViewBasis view_basis(const Scene::ViewSection& view);
// Object voxel index -> final-image pixel (x, y), pixel centres at integers.
std::array<double, 2> project_to_image(const Scene::ViewSection& view, const Volume& volume,
                                       const ViewBasis& basis, const std::array<double, 3>& voxel);

}  // namespace vpsim

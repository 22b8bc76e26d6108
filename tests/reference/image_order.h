// An independent image-order raycaster, the reference the golden is proven
// against. Double precision, one ray per final-image pixel centre, fine
// uniform steps along the ray, its own trilinear field, gradient, transfer
// function, opacity correction, Phong, crop, clip and compositing. It shares
// no code with golden/ beyond the scene and volume types, the loaders and the
// scene-level camera (view_basis, project_to_image).
//
// What it models (post-classification only, trilinear only):
//   field f(x) = trilinear of the voxels, addresses clamped (edge extension),
//   samples count only inside [0, N-1]^3 (voxel index space);
//   ray of pixel (x, y): the line of points projecting onto (x, y), marched
//   from where it enters the volume box to where it leaves, samples at the
//   midpoints of n equal steps of at most `step_mm`;
//   colour = TF(f / max) with α' = 1 - (1 - α)^(step/Δ0), associated;
//   Phong on n = -∇f/|∇f| (central differences of f, h = 1 voxel), each
//   light contributing only where n·L > 0;
//   front-to-back (also for back-to-front, the same sum), then over the
//   background; MIP / MinIP / LMIP grey. Early termination is ignored.
#pragma once

#include <array>
#include <vector>

#include "golden/scene.h"
#include "golden/volume.h"

namespace vpsim::ref {

struct Options {
  double step_fraction = 0.25;  // step = this times the smallest voxel spacing (mm)
};

struct Image {
  int width = 0, height = 0;
  std::vector<std::array<double, 3>> rgb;  // final colour (over the background)
  std::vector<double> alpha;               // accumulated opacity before the background
  const std::array<double, 3>& at(int x, int y) const { return rgb[size_t(y) * size_t(width) + size_t(x)]; }
};

// Renders the final image of `scene` (its view section gives size, camera and
// background). Throws std::invalid_argument for features it does not model.
Image render(const Scene& scene, const Volume& volume, const Options& options = {});

// The pieces, exposed for tests of the reference itself.
double field(const Volume& volume, const std::array<double, 3>& p);          // raw voxel units
std::array<double, 3> field_gradient_mm(const Volume& volume, const std::array<double, 3>& p);
std::array<double, 4> transfer(const std::vector<TfPoint>& points, double x);  // non-associated

}  // namespace vpsim::ref

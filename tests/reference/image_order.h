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

#include "golden/scene/scene.h"
#include "golden/volumes/volume.h"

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

// The pieces, exposed for tests of the reference itself and for comparing
// the golden's samples with the reference at the same positions. Positions
// are object voxel coordinates (x, y, z); colours (r, g, b, a).
using Rgba = std::array<double, 4>;
double field(const Volume& volume, const std::array<double, 3>& p);          // raw voxel units
std::array<double, 3> field_gradient_mm(const Volume& volume, const std::array<double, 3>& p);
Rgba transfer(const std::vector<TfPoint>& points, double x);  // non-associated
// The TF at normalised value x with α' = 1 - (1 - α)^exponent (exponent =
// sample spacing / Δ0), associated: (α' r, α' g, α' b, α').
Rgba classify(const std::vector<TfPoint>& points, double x, double exponent);
// Crop and clip of the scene at p: 0 drops the sample, else its opacity weight.
double visibility(const Scene& scene, const Volume& volume, const std::array<double, 3>& p);

// Phong of the scene's shading section, lights and viewer in object physical
// space: shade() takes an associated colour and the field's gradient (value
// units per mm, object axes) and returns the shaded colour, α unchanged.
class Lighting {
 public:
  explicit Lighting(const Scene& scene);
  Rgba shade(const Rgba& c, const std::array<double, 3>& gradient_mm) const;
  // The lights' directions (unit, toward the light) and the view vector
  // (unit, toward the viewer), object physical space.
  std::vector<std::array<double, 3>> light_directions() const;
  const std::array<double, 3>& to_viewer() const { return to_viewer_; }

 private:
  struct Light3 {
    std::array<double, 3> dir, color;
  };
  std::vector<Light3> lights_;
  std::array<double, 3> to_viewer_{0, 0, 0};
  Scene::ShadingSection shading_;
};

// One compositing step of an associated sample (already weighted) into the
// accumulated colour: front to back, C += (1 - A) c; back to front, C = c + (1 - a) C.
Rgba front_to_back(const Rgba& acc, const Rgba& sample);
Rgba back_to_front(const Rgba& acc, const Rgba& sample);

}  // namespace vpsim::ref

// The scene: one description of a render, shared by the golden raycaster and
// the hardware model. Read from TOML (docs/scene.md lists every key), with
// command-line overrides; every key is validated, unknown keys are errors.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace vpsim {

enum class ClassifyOrder { Post, Pre, Preintegrated };
enum class CompositeMode { FrontToBack, BackToFront, Mip, MinIp, Lmip };
enum class Interpolation { Trilinear, Nearest };
enum class GradientEstimator {
  SampleGrid,         // central differences of samples (x, y); z at voxels, interpolated (VolumePro)
  VoxelInterpolated,  // central differences at voxels, then interpolated
};
enum class GmMode { Off, Step, Table };
enum class CropPreset { None, SubVolume, Cross, InvertedCross, Fence, InvertedFence };
enum class ClipKeep { Inside, Outside };

using Vec3d = std::array<double, 3>;

// Transfer-function control point; value is normalised to [0, 1] of the voxel range.
struct TfPoint {
  double value = 0, r = 0, g = 0, b = 0, a = 0;
  bool operator==(const TfPoint&) const = default;
};

// A directional light, given in view space: +z points from the volume to the
// viewer, +y up, +x right. direction points toward the light.
struct Light {
  Vec3d direction{0, 0, 1};
  Vec3d color{1, 1, 1};
  bool operator==(const Light&) const = default;
};

struct ClipPlane {
  Vec3d normal{0, 0, 1};      // object space; normalised on load
  double distance = 0;        // plane n·p = distance, p in mm from the volume centre
  std::optional<double> thickness;  // slab [distance, distance+thickness]; none = half-space n·p >= distance
  double falloff = 0;         // mm over which opacity ramps to zero outside what is kept
  ClipKeep keep = ClipKeep::Inside;
  bool operator==(const ClipPlane&) const = default;
};

struct Scene {
  struct VolumeSection {
    std::string source = "builtin:marschner-lobb?n=64&bits=12";
    int bits = 0;                                  // 0 = auto
    std::optional<std::array<double, 2>> window;   // source-value window; none = auto
    std::optional<Vec3d> spacing;                  // override of the file's spacing
    double max_mib = 256;                          // memory limit for voxels (docs/volumes.md)
    bool operator==(const VolumeSection&) const = default;
  } volume;

  struct ViewSection {
    double azimuth = 30, elevation = 20, roll = 0;  // degrees
    std::optional<Vec3d> direction;  // viewing direction (eye toward volume); replaces az/el
    Vec3d up{0, 1, 0};               // used with direction
    int width = 512, height = 512;   // final image, pixels
    double zoom = 1.0;               // 1 = the volume's diagonal fits the smaller image side
    Vec3d background{0, 0, 0};
    bool operator==(const ViewSection&) const = default;
  } view;

  struct ClassificationSection {
    ClassifyOrder order = ClassifyOrder::Post;
    std::vector<TfPoint> points;  // piecewise-linear RGBA; default set by the loader
    std::string table_file;       // alternative to points: rows of "r g b a" (table_size rows)
    int table_size = 4096;        // 256..4096
    bool opacity_correction = true;
    double reference_spacing = 0;  // Δ0 in mm; 0 = the smallest voxel spacing
    int preintegration_size = 256; // entries per axis of the 2D table (16..1024)
    struct GradientModulation {
      GmMode mode = GmMode::Off;
      double threshold = 0;  // step: |∇| (normalised value per mm) at which the factor becomes 1
      std::vector<std::array<double, 2>> points;  // table: [|∇|, factor] pairs, increasing |∇|
      bool opacity = true, diffuse = false, specular = false;
      bool operator==(const GradientModulation&) const = default;
    } gradient_modulation;
    bool operator==(const ClassificationSection&) const = default;
  } classification;

  struct ShadingSection {
    bool enabled = true;  // Phong
    double ambient = 0.3, diffuse = 0.7, specular = 0.3, exponent = 20;
    std::vector<Light> lights;  // default set by the loader: one headlight
    bool operator==(const ShadingSection&) const = default;
  } shading;

  struct CompositingSection {
    CompositeMode mode = CompositeMode::FrontToBack;
    double lmip_threshold = 0.5;  // normalised value
    double early_termination = 0;  // opacity in (0,1]; 0 = off (golden only)
    bool operator==(const CompositingSection&) const = default;
  } compositing;

  struct SamplingSection {
    int supersampling = 1;  // 1, 2, 4, 8 samples per slice interval
    Interpolation interpolation = Interpolation::Trilinear;
    GradientEstimator gradient = GradientEstimator::SampleGrid;
    bool operator==(const SamplingSection&) const = default;
  } sampling;

  struct CropSection {
    bool enabled = false;
    CropPreset preset = CropPreset::None;  // None = use mask
    unsigned mask = 0x7ffffff;  // 27-region mask, bit (rx + 3 ry + 9 rz) keeps that region
    std::array<double, 2> x{0, 0}, y{0, 0}, z{0, 0};  // slab bounds, voxel index units
    bool operator==(const CropSection&) const = default;
  } crop;

  std::vector<ClipPlane> clip;  // up to 4

  bool operator==(const Scene&) const = default;
};

// The 27-region mask of a preset (VTK's values).
unsigned crop_preset_mask(CropPreset preset);

// Parses and validates a scene from TOML text; `origin` names the text in
// errors (a file path, "<default>"). Overrides are "dotted.key=value" strings,
// the value parsed as TOML (a bare word is taken as a string); they are merged
// into the file's table before validation. Throws InputError naming the key
// and value on any problem.
Scene parse_scene(const std::string& toml_text, const std::string& origin,
                  const std::vector<std::string>& overrides = {});
Scene load_scene_file(const std::string& path, const std::vector<std::string>& overrides = {});
Scene default_scene(const std::vector<std::string>& overrides = {});

// The fully resolved scene as TOML: every key with the value used.
std::string scene_to_toml(const Scene& scene);

// Every dotted key the reader looks for in `toml_text`, given or not
// (elements of arrays of tables as "clip.0.normal"), whatever the values;
// what the tests hold scene_to_toml's keys against.
std::vector<std::string> scene_keys_asked(const std::string& toml_text);

// The loader's defaults for what the struct leaves empty: the transfer
// function (an opaque Marschner–Lobb isosurface at 0.5) and one white headlight.
std::vector<TfPoint> default_tf_points();
std::vector<Light> default_lights();

// The names used in scene files ("post", "front-to-back", "inverted-fence", ...).
const char* to_string(ClassifyOrder v);
const char* to_string(CompositeMode v);
const char* to_string(Interpolation v);
const char* to_string(GradientEstimator v);
const char* to_string(GmMode v);
const char* to_string(CropPreset v);
const char* to_string(ClipKeep v);

}  // namespace vpsim

// The `vpsim` Python module (README "Python"): one frame on the modelled
// hardware (run) or the golden raycaster (golden), from scenes and hardware
// configurations given as dicts, files or preset names, through the same
// parsers and checks as the vpsim command; and a sweep's table (read_sweep).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>

#include "golden/frame/frame.h"
#include "golden/frame/warp.h"
#include "golden/input/errors.h"
#include "golden/input/input_file.h"
#include "golden/input/quote.h"
#include "golden/raycaster.h"
#include "golden/scene/scene.h"
#include "hwmodel/chip.h"
#include "hwmodel/hw_config.h"
#include "tools/python/toml_from_python.h"
#include "traces/summaries/summary.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace vpsim::python {
namespace {

// None: the default scene; a dict: its keys as a scene file would hold them; a str: a scene file.
Scene scene_of(const py::object& scene, const py::object& volume, const py::object& scene_overrides) {
  const std::vector<std::string> o = overrides(scene_overrides, "scene_overrides");
  Scene s;
  if (scene.is_none()) s = default_scene(o);
  else if (py::isinstance<py::dict>(scene)) s = parse_scene(toml_document(scene.cast<py::dict>(), "scene"), "scene", o);
  else if (py::isinstance<py::str>(scene) || py::isinstance(scene, py::module_::import("pathlib").attr("PurePath")))
    s = load_scene_file(py::str(scene).cast<std::string>(), o);
  else fail_input("scene: expected None, a dict or a file name");
  if (!volume.is_none()) s.volume.source = py::str(volume).cast<std::string>();
  return s;
}

// A dict: its keys as a hardware file would hold them; a str: a preset name or a file.
hw::HwConfig hw_of(const py::object& hw, const py::object& hw_overrides) {
  const std::vector<std::string> o = overrides(hw_overrides, "hw_overrides");
  if (py::isinstance<py::dict>(hw)) return hw::parse_hw_config(toml_document(hw.cast<py::dict>(), "hw"), "hw", o);
  if (py::isinstance<py::str>(hw) || py::isinstance(hw, py::module_::import("pathlib").attr("PurePath")))
    return hw::load_hw_config(py::str(hw).cast<std::string>(), o);
  fail_input("hw: expected a dict, a preset name or a file name");
}

// H x W x 4 float32 (RGBA), row y of the image in row y.
py::array_t<float> array_of(const Image& image) {
  py::array_t<float> a({size_t(image.height), size_t(image.width), size_t(4)});
  float* out = a.mutable_data();
  for (const arith::Rgba& p : image.pixels) {
    *out++ = p.r;
    *out++ = p.g;
    *out++ = p.b;
    *out++ = p.a;
  }
  return a;
}

py::dict run(const py::object& scene, const py::object& hw, const py::object& volume, const py::object& scene_overrides,
             const py::object& hw_overrides) {
  const Scene s = scene_of(scene, volume, scene_overrides);
  const hw::HwConfig config = hw_of(hw, hw_overrides);
  std::optional<Volume> v;
  std::optional<FrameSetup> frame;
  std::optional<hw::ChipResult> r;
  Image image;
  {
    py::gil_scoped_release free;
    v.emplace(load_scene_volume(s));
    frame.emplace(make_frame(s, *v, config.formats));
    r.emplace(hw::simulate(config, *frame, *v));
    image = warp_to_image(r->base_plane, *frame);
  }
  py::dict stats;
  for (const auto& e : r->stats) stats[py::str(e.name)] = e.value;
  const double frame_s = double(r->cycles) / (config.clock_mhz() * 1e6);
  stats["cycles"] = r->cycles;
  stats["samples"] = r->samples;
  stats["onchip_sram"] = r->sram_bits;
  stats["frame_time"] = frame_s * 1e3;
  stats["fps"] = 1 / frame_s;
  stats["wall_s"] = r->wall_s;
  py::dict out;
  out["stats"] = stats;
  out["base_plane"] = array_of(r->base_plane);
  out["image"] = array_of(image);
  out["scene"] = scene_to_toml(s);
  out["hw"] = hw::hw_config_to_toml(config);
  return out;
}

py::dict golden(const py::object& scene, const py::object& volume, const py::object& scene_overrides, int threads) {
  if (threads < 0) fail_input("threads: must be 0 (all) or more, got " + std::to_string(threads));
  const Scene s = scene_of(scene, volume, scene_overrides);
  std::optional<Volume> v;
  std::optional<FrameSetup> frame;
  std::optional<GoldenResult> r;
  Image image;
  {
    py::gil_scoped_release free;
    v.emplace(load_scene_volume(s));
    frame.emplace(make_frame(s, *v));
    r.emplace(render_golden(*frame, *v, threads));
    image = warp_to_image(r->base_plane, *frame);
  }
  py::dict stats;
  stats["samples"] = r->stats.samples;
  stats["composited"] = r->stats.composited;
  stats["rays"] = r->stats.rays;
  stats["wall_s"] = r->stats.wall_s;
  py::dict out;
  out["stats"] = stats;
  out["base_plane"] = array_of(r->base_plane);
  out["image"] = array_of(image);
  out["scene"] = scene_to_toml(s);
  return out;
}

// DIR/results.jsonl as rows (dicts keyed as results.csv's header, in its
// order); a pandas DataFrame when pandas imports.
py::object read_sweep(const py::object& dir) {
  const std::string path = (fs::path(py::str(dir).cast<std::string>()) / "results.jsonl").string();
  const std::string text = read_input_file(path, path, kMaxTextFileBytes * 16, "sweep tables");
  const py::object loads = py::module_::import("json").attr("loads");
  py::list rows;
  for (size_t start = 0, end; start < text.size(); start = end + 1) {
    end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (end == start) continue;
    try {
      rows.append(loads(text.substr(start, end - start)));
    } catch (const py::error_already_set&) {
      fail_input(quote_input(path) + ": not a table written by vpsim sweep (a line is no JSON)");
    }
  }
  try {
    return py::module_::import("pandas").attr("DataFrame")(rows);
  } catch (const py::error_already_set& e) {
    if (!e.matches(PyExc_ImportError)) throw;
    return py::object(std::move(rows));
  }
}

// Installed (P/lib/pythonX.Y/dist-packages/vpsim*.so), the presets are in
// P/share/vpsim/presets, as the installed command finds them; a build tree's
// module finds them in the source tree (hwmodel/preset_dir.h).
void find_installed_presets() {
  if (const char* env = std::getenv("VPSIM_PRESET_DIR"); env && *env) return;
  Dl_info info;
  if (!dladdr(reinterpret_cast<void*>(&find_installed_presets), &info) || !info.dli_fname) return;
  std::error_code ec;
  const fs::path presets =
      fs::absolute(info.dli_fname, ec).parent_path().parent_path().parent_path().parent_path() / "share/vpsim/presets";
  if (!ec && fs::is_directory(presets, ec)) setenv("VPSIM_PRESET_DIR", presets.c_str(), 1);
}

}  // namespace
}  // namespace vpsim::python

PYBIND11_MODULE(vpsim, m) {
  using namespace vpsim::python;
  namespace py = pybind11;
  find_installed_presets();
  m.doc() = "vpsim: a cycle-level model of VolumePro-style volume-rendering hardware and its golden raycaster";
  // Bad input is a ValueError with vpsim's one-line message; a broken
  // invariant of the model (InternalError, sim::SimError) a RuntimeError.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const vpsim::InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    }
  });
  m.def("run", &run, py::arg("scene") = py::none(), py::arg("hw") = "vp500", py::arg("volume") = py::none(),
        py::arg("scene_overrides") = py::none(), py::arg("hw_overrides") = py::none(),
        "One frame on the modelled hardware, as `vpsim run` renders it.\n\n"
        "scene: None (the default scene), a dict (a scene file's keys) or a file name; hw: a preset name, a file\n"
        "name or a dict; volume: a volume spec or file (replaces volume.source); scene_overrides, hw_overrides:\n"
        "[\"key=value\", ...] as -p / -H take them, or {key: value}.\n"
        "Returns {'stats': {name: value, ..., 'cycles', 'samples', 'onchip_sram', 'fps', 'frame_time' (ms)},\n"
        "'base_plane', 'image': float32 arrays H x W x 4 (RGBA), 'scene', 'hw': the resolved TOML}.\n"
        "Bad input raises ValueError with vpsim's one-line message.");
  m.def("golden", &golden, py::arg("scene") = py::none(), py::arg("volume") = py::none(),
        py::arg("scene_overrides") = py::none(), py::arg("threads") = 0,
        "One frame of the golden raycaster, as `vpsim golden` renders it (arguments as run's).\n"
        "Returns {'stats': {'samples', 'composited', 'rays', 'wall_s'}, 'base_plane', 'image', 'scene'}.");
  m.def("read_sweep", &read_sweep, py::arg("dir"),
        "The table of a `vpsim sweep` folder (DIR/results.jsonl): a pandas DataFrame when pandas imports,\n"
        "else a list of dicts; columns named as results.csv's header ('fps [frames/s]', ...).");
  m.attr("__version__") = vpsim::vpsim_version();
}

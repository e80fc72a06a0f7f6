// Panoramas: Camera (render::CameraModel), frame_rotations (the CLI's matchFrames) and render
// (the CLI's stitch: prefilter, then the Vulkan renderer or the CPU reference of the same math).
#include <nanobind/stl/array.h>
#include <nanobind/stl/filesystem.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "arrays.hpp"
#include "bindings.hpp"
#include "ukfpano/media/lens_file.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::python {
namespace {

/// Widest panorama render() makes, as the CLI's --width (band by band beyond one region).
constexpr int kMaxWidth = 65536;

render::CameraModel makeCamera(const std::string& kind_name, int width, int height,
                               std::optional<float> fx, std::optional<float> fy,
                               std::optional<float> cx, std::optional<float> cy,
                               std::optional<std::array<float, 5>> distortion) {
  const std::optional<render::CameraKind> kind = render::parseCameraKind(kind_name);
  if (!kind)
    throw nb::value_error(
        ("kind: must be pinhole, equiangular, fisheye or radtan, got '" + kind_name + "'").c_str());
  const bool lens = *kind == render::CameraKind::kFisheye || *kind == render::CameraKind::kRadTan;
  render::CameraModel m = *kind == render::CameraKind::kEquiangular ? render::defaultEquiangular()
                                                                    : render::defaultPinhole();
  // As the CLI's --camera: the default models are for 320 x 240 frames, and scale with the
  // frame only when focal lengths are given.
  if ((lens || width != m.width || height != m.height) && !(fx && fy))
    throw nb::value_error(
        ("Camera: the default " + kind_name + " model is for 320 x 240 frames" +
         (lens ? "" : ", not " + std::to_string(width) + " x " + std::to_string(height)) +
         ": give fx and fy (and cx, cy)")
            .c_str());
  if (!lens && distortion)
    throw nb::value_error(("distortion: the " + kind_name + " model has none").c_str());
  const float px = cx.value_or(float(width - 1) * 0.5f), py = cy.value_or(float(height - 1) * 0.5f);
  if (lens) {
    m = render::makeLens(*kind, width, height, *fx, *fy, px, py,
                         distortion.value_or(std::array<float, 5>{}));
  } else {
    m.width = width;
    m.height = height;
    m.fx = fx.value_or(m.fx);
    m.fy = fy.value_or(m.fy);
    m.cx = px;
    m.cy = py;
  }
  if (const auto problem = render::cameraModelProblem(m))
    throw nb::value_error(("Camera: " + *problem).c_str());
  return m;
}

/// Collects the bands of a panorama wider than one region into one image.
class ImageSink : public render::RowSink {
 public:
  explicit ImageSink(Rgba8Image& image) : image_(image) {}
  void write(const Rgba8Image& rows) override {
    std::copy(rows.pixels.begin(), rows.pixels.end(),
              image_.pixels.begin() + std::ptrdiff_t(offset_));
    offset_ += rows.pixels.size();
  }

 private:
  Rgba8Image& image_;
  std::size_t offset_ = 0;
};

std::unique_ptr<render::Renderer> openRenderer(nb::handle device) {
  render::RendererOptions options;
  if (device.is_none()) {
    // As `demo`: the Vulkan device when there is one, else the CPU reference.
    try {
      return render::makeRenderer(options);
    } catch (const render::NoVulkanDevice&) {
      options.cpu = true;
      return render::makeRenderer(options);
    }
  }
  if (nb::isinstance<nb::str>(device)) {
    if (text(device) != "cpu")
      throw nb::value_error("device: must be None, 'cpu' or a Vulkan device index");
    options.cpu = true;
  } else {
    const int index = nb::cast<int>(device);
    if (index < 0) throw nb::value_error("device: a Vulkan device index is >= 0");
    options.device = index;
  }
  return render::makeRenderer(options);
}

nb::ndarray<nb::numpy, std::uint8_t> renderPanorama(
    nb::handle frames, nb::handle rotations, int width, std::optional<int> height,
    const std::string& projection, double lat_max_deg, const render::CameraModel& camera,
    const std::string& blend, float sharpen, nb::handle device) {
  const InArray<std::uint8_t> f = cameraFrames(frames, camera);
  const std::size_t k = f.shape(0);
  const InArray<double> R = asArray<double>(rotations, "R_world_cam", {-1, 3, 3}, "K");
  requireRows("R_world_cam", R.shape(0), "frames", k);
  const std::optional<render::Projection> proj = render::parseProjection(projection);
  if (!proj)
    throw nb::value_error(
        ("projection: must be equirect or cylindrical, got '" + projection + "'").c_str());
  const std::optional<render::Blend> bl = render::parseBlend(blend);
  if (!bl)
    throw nb::value_error(
        ("blend: must be feather, latest or multiband, got '" + blend + "'").c_str());
  if (width < 16 || width > kMaxWidth)
    throw nb::value_error(
        ("width: must be in [16, " + std::to_string(kMaxWidth) + "], got " + std::to_string(width))
            .c_str());
  if (!(lat_max_deg >= 1.0 && lat_max_deg <= 89.0))
    throw nb::value_error("lat_max_deg: must be in [1, 89]");
  if (!(sharpen >= 0.0f && sharpen <= 0.45f))
    throw nb::value_error("sharpen: must be in [0, 0.45]");
  render::PanoramaSpec pano;
  pano.projection = *proj;
  pano.lat_max_rad = float(lat_max_deg * std::numbers::pi / 180.0);
  pano.width = width;
  pano.height = height.value_or(render::naturalHeight(pano.projection, width, pano.lat_max_rad));
  if (pano.height < 8 || pano.height > kMaxWidth)
    throw nb::value_error(("height: must be in [8, " + std::to_string(kMaxWidth) + "], got " +
                           std::to_string(pano.height))
                              .c_str());
  if (*bl == render::Blend::kMultiband && !render::fitsOneGo(pano))
    throw nb::value_error("blend: multiband renders panoramas of at most 16384 x 8192");

  FrameStack stack;
  stack.ts.assign(k, 0.0);
  render::CompositeJob job;
  job.pano = pano;
  job.camera = camera;
  job.blend = *bl;
  job.frames = &stack;
  const double* r = R.data();
  std::unique_ptr<render::Renderer> renderer = openRenderer(device);
  Rgba8Image image;
  {
    nb::gil_scoped_release unlocked;
    copyFrames(f, stack);
    render::sharpenFrames(stack, sharpen);
    for (std::uint32_t i = 0; i < k; ++i) {
      glm::mat3 m;
      for (int col = 0; col < 3; ++col)
        for (int row = 0; row < 3; ++row) m[col][row] = float(r[9 * i + 3 * row + col]);
      job.frame_index.push_back(i);
      job.R_world_cam.push_back(m);
    }
    if (render::fitsOneGo(pano)) {
      image = render::stitch(*renderer, job);
    } else {
      image = Rgba8Image(pano.width, pano.height);
      ImageSink sink(image);
      render::stitchInto(*renderer, job, sink, {});
    }
  }
  return ownedArray<std::uint8_t, std::uint8_t>(
      std::move(image.pixels), {std::size_t(pano.height), std::size_t(pano.width), 4});
}

}  // namespace

void bindRender(nb::module_& m) {
  nb::class_<render::CameraModel>(
      m, "Camera",
      "A camera model (docs/conventions.md#camera-model): pinhole, equiangular, fisheye or "
      "radtan. Camera() is the default 320 x 240 pinhole of the ESE650 camera; other sizes "
      "need fx and fy; fisheye and radtan need fx, fy and their distortion (OpenCV's order).")
      .def(
          "__init__",
          [](render::CameraModel* p, const std::string& kind, int width, int height,
             std::optional<float> fx, std::optional<float> fy, std::optional<float> cx,
             std::optional<float> cy, std::optional<std::array<float, 5>> distortion) {
            new (p)
                render::CameraModel(makeCamera(kind, width, height, fx, fy, cx, cy, distortion));
          },
          nb::arg("kind") = "pinhole", nb::arg("width") = 320, nb::arg("height") = 240,
          nb::arg("fx").none() = nb::none(), nb::arg("fy").none() = nb::none(),
          nb::arg("cx").none() = nb::none(), nb::arg("cy").none() = nb::none(),
          nb::arg("distortion").none() = nb::none())
      .def_static("from_lens_file", &media::readLensFile, nb::arg("path"),
                  "An OpenCV calibration file (YAML, JSON or XML), as the CLI's --lens.")
      .def_prop_ro(
          "kind",
          [](const render::CameraModel& c) { return std::string(render::toString(c.kind)); })
      .def_ro("width", &render::CameraModel::width)
      .def_ro("height", &render::CameraModel::height)
      .def_ro("fx", &render::CameraModel::fx)
      .def_ro("fy", &render::CameraModel::fy)
      .def_ro("cx", &render::CameraModel::cx)
      .def_ro("cy", &render::CameraModel::cy)
      .def_ro("distortion", &render::CameraModel::distortion)
      .def("__repr__", [](const render::CameraModel& c) {
        return "Camera(" + std::string(render::toString(c.kind)) + ", " + std::to_string(c.width) +
               " x " + std::to_string(c.height) + ", fx=" + std::to_string(c.fx) +
               ", fy=" + std::to_string(c.fy) + ", cx=" + std::to_string(c.cx) +
               ", cy=" + std::to_string(c.cy) + ")";
      });

  m.def(
      "frame_rotations",
      [](nb::handle ts, nb::handle t, nb::handle q, nb::handle valid, double time_offset_s,
         double max_gap_s) {
        const InArray<double> frame_ts = asArray<double>(ts, "ts", {-1}, "K");
        const RotationLog log = rotationLog(t, q, valid, "t", "q_world_body", "valid");
        const std::vector<double> times(frame_ts.data(), frame_ts.data() + frame_ts.shape(0));
        const render::MatchedFrames matched =
            render::matchFrames(times, log, time_offset_s, max_gap_s);
        const std::size_t n = matched.frame_index.size();
        nb::ndarray<nb::numpy, std::int64_t> index = newArray<std::int64_t>({n});
        nb::ndarray<nb::numpy, double> R = newArray<double>({n, 3, 3});
        for (std::size_t i = 0; i < n; ++i) {
          index.data()[i] = matched.frame_index[i];
          for (int row = 0; row < 3; ++row)
            for (int col = 0; col < 3; ++col)
              R.data()[9 * i + 3 * row + col] = matched.R_world_cam[i][col][row];
        }
        return nb::make_tuple(index, R);
      },
      nb::sig("def frame_rotations(ts: numpy.typing.ArrayLike, t: numpy.typing.ArrayLike, "
              "q_world_body: numpy.typing.ArrayLike, valid: numpy.typing.ArrayLike | None = None, "
              "*, time_offset_s: float = 0.0, max_gap_s: float = 0.1) -> "
              "tuple[numpy.typing.NDArray[numpy.int64], numpy.typing.NDArray[numpy.float64]]"),
      nb::arg("ts"), nb::arg("t"), nb::arg("q_world_body"), nb::arg("valid").none() = nb::none(),
      nb::kw_only(), nb::arg("time_offset_s") = 0.0, nb::arg("max_gap_s") = 0.1,
      "The rotation of each frame stamped ts (captured at ts - time_offset_s on the log's "
      "clock), slerped from the log as the CLI's render does: (index (M,) of the frames that "
      "got one, R_world_cam (M, 3, 3)). Frames outside the log or in a gap longer than "
      "max_gap_s are left out.");

  m.def("_render", &renderPanorama, nb::arg("frames"), nb::arg("R_world_cam"), nb::kw_only(),
        nb::arg("width") = 2048, nb::arg("height").none() = nb::none(),
        nb::arg("projection") = "equirect", nb::arg("lat_max_deg") = 75.0, nb::arg("camera"),
        nb::arg("blend") = "feather", nb::arg("sharpen") = render::kDefaultSharpen,
        nb::arg("device").none() = nb::none(),
        "The panorama (H, W, 4) uint8 RGBA (alpha 0 where no frame lands) of frames (K, H, W, "
        "3 or 4) uint8 with R_world_cam (K, 3, 3): the CLI's render after its prefilter. "
        "device: None (Vulkan, else the CPU reference), 'cpu', or a Vulkan device index.");
}

}  // namespace ukfpano::python

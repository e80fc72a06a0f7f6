// Streaming against gathered rendering: FrameAccumulator against Renderer::render, and
// render::stitchStreamed against planStitch + sharpenFrames + stitchInto, bit for bit.
#include <stdexcept>

#include "render_support.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/stream_stitch.hpp"

namespace ukfpano::render {
namespace {

using test::gpuContext;

/// The default pinhole at a quarter of its size (80 x 60, the same field of view): the tests
/// are about the order of the sums, not the pixels' count.
CameraModel smallPinhole() {
  CameraModel m = defaultPinhole();
  m.width = 80;
  m.height = 60;
  m.fx *= 0.25f;
  m.fy *= 0.25f;
  m.cx = (m.width - 1) * 0.5f;
  m.cy = (m.height - 1) * 0.5f;
  return m;
}

/// Frames [begin, end) of `frames` as a stack of their own (a batch as a reader delivers it).
FrameStack slice(const FrameStack& frames, std::size_t begin, std::size_t end) {
  FrameStack s;
  s.width = frames.width;
  s.height = frames.height;
  s.ts.assign(frames.ts.begin() + std::ptrdiff_t(begin), frames.ts.begin() + std::ptrdiff_t(end));
  s.rgba.assign(frames.frame(begin), frames.frame(begin) + (end - begin) * frames.frameBytes());
  return s;
}

/// The renderers under test: the CPU reference, the GPU with its default batch buffer (one
/// dispatch here) and with 3 frames per dispatch (first, middle and last passes).
std::vector<std::pair<std::string, std::unique_ptr<Renderer>>> renderers() {
  std::vector<std::pair<std::string, std::unique_ptr<Renderer>>> r;
  r.emplace_back("cpu", std::make_unique<CpuRenderer>(2));
  if (gpuContext()) {
    r.emplace_back("gpu", std::make_unique<GpuRenderer>(*gpuContext()));
    r.emplace_back(
        "gpu, 3 frames a dispatch",
        std::make_unique<GpuRenderer>(*gpuContext(), GpuRenderOptions{.max_frames_per_batch = 3}));
  }
  return r;
}

// Uneven batches (one frame, several dispatches' worth, a batch whose frames all miss the
// region), a region off the origin, both blends: the same bits as one render of every frame.
TEST(StreamStitch, AccumulatorEqualsOneRenderBitForBit) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = smallPinhole();
  const Rgba8Image world = sim::proceduralWorld(256);
  const auto R = test::hardOrientations(9);  // 16 frames: seam, poles, random
  const FrameStack frames = test::framesOf(cam, world, R);
  const std::vector<std::size_t> cuts = {0, 1, 8, 9, 12, 16};
  for (Blend blend : {Blend::kFeather, Blend::kLatest}) {
    const CompositeJob job = test::jobOf({256, 128}, cam, blend, frames, R);
    for (const Region& region : {job.fullRegion(), Region{70, 31, 150, 80}}) {
      for (auto& [name, renderer] : renderers()) {
        SCOPED_TRACE(name + ", " + toString(blend) + ", region x " + std::to_string(region.x));
        const Rgba8Image whole = renderer->render(job, region);
        const std::unique_ptr<FrameAccumulator> acc = renderer->accumulate(job, region);
        for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
          const FrameStack batch = slice(frames, cuts[c], cuts[c + 1]);
          CompositeJob part = job;
          part.frames = &batch;
          part.frame_index.clear();
          for (std::uint32_t k = 0; k < batch.count(); ++k) part.frame_index.push_back(k);
          part.R_world_cam.assign(R.begin() + std::ptrdiff_t(cuts[c]),
                                  R.begin() + std::ptrdiff_t(cuts[c + 1]));
          acc->add(part);
        }
        const Rgba8Image streamed = acc->finish();
        EXPECT_GT(whole.coveredPixels(), 0u);
        EXPECT_TRUE(streamed.pixels == whole.pixels) << "images differ";
      }
    }
  }
  test::expectNoValidationMessages();
}

/// Rows as they arrive, joined.
class Rows final : public RowSink {
 public:
  explicit Rows(int width) { image.width = width; }
  void write(const Rgba8Image& rows) override {
    EXPECT_EQ(rows.width, image.width);
    image.pixels.insert(image.pixels.end(), rows.pixels.begin(), rows.pixels.end());
    image.height += rows.height;
    ++writes;
  }
  Rgba8Image image;
  int writes = 0;
};

/// A rotation log at 10 Hz whose samples are the frames' rotations (frames at 1 Hz in between
/// samples would be slerped: here each frame time is a sample time).
RotationLog logOf(const std::vector<glm::mat3>& R, const std::vector<double>& ts) {
  RotationLog log;
  for (std::size_t k = 0; k < R.size(); ++k) {
    Mat3 m;
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) m(r, c) = R[k][c][r];
    log.t.push_back(ts[k]);
    log.q_world_body.push_back(Quat(m));
    log.valid.push_back(true);
  }
  return log;
}

/// Batches of `batch` frames of `frames`, counting the passes opened.
OpenFrameBatches batchesOf(const FrameStack& frames, std::size_t batch, int& passes) {
  return [&frames, batch, &passes]() -> FrameBatches {
    ++passes;
    auto next = std::make_shared<std::size_t>(0);
    return [&frames, batch, next] {
      const std::size_t begin = *next, end = std::min(frames.count(), begin + batch);
      *next = end;
      return slice(frames, begin, end);
    };
  };
}

// The streamed pipeline against the gathered one: frames outside the rotation log skipped,
// the prefilter on, whole and in bands of regions (one pass over the input per region), with
// and without exposure compensation (per-frame gains: each batch takes its frames' own).
TEST(StreamStitch, PipelineEqualsTheGatheredStitch) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = smallPinhole();
  const Rgba8Image world = sim::proceduralWorld(256);
  const auto R = test::hardOrientations(11);          // 18 frames
  FrameStack frames = test::framesOf(cam, world, R);  // ts 0, 1, ... 17
  // The log covers frames 2..15: the first two and last two are outside it.
  const RotationLog log =
      logOf({R.begin() + 2, R.end() - 2}, {frames.ts.begin() + 2, frames.ts.end() - 2});
  StitchOptions so{.pano = {256, 128}, .blend = Blend::kFeather, .time_offset_s = 0.0};
  FrameStack sharpened = frames;
  sharpenFrames(sharpened, kDefaultSharpen);
  PhotometricModel model{.gains = {}, .vignetting = {-0.3f, 0.05f, 0.0f}};
  for (std::size_t k = 0; k < frames.count(); ++k)
    model.gains.emplace_back(0.7f + 0.05f * float(k), 1.0f, 1.2f - 0.02f * float(k));
  const BandOptions banded{.rows = 48, .region_width = 100, .force = true};
  for (const bool compensate : {false, true})
    for (auto& [name, renderer] : renderers()) {
      so.photometric = compensate ? std::optional(model) : std::nullopt;
      const StitchPlan plan = planStitch(sharpened, cam, log, so);
      ASSERT_EQ(plan.matched.outside_range, 4u);
      // Compensated: banded only (regions off the origin; the time the test takes).
      for (const BandOptions& bands :
           compensate ? std::vector{banded} : std::vector{BandOptions{}, banded}) {
        SCOPED_TRACE(name + (bands.force ? ", banded" : ", whole") +
                     (compensate ? ", compensated" : ""));
        Rows gathered(so.pano.width), streamed(so.pano.width);
        const double covered = stitchInto(*renderer, plan.job, gathered, bands);
        int passes = 0;
        const StreamedStitch r = stitchStreamed(
            *renderer, batchesOf(frames, 5, passes), cam, log,
            {.stitch = so, .sharpen = kDefaultSharpen, .expected_frames = 18}, streamed, bands);
        EXPECT_EQ(r.frames_read, frames.count());
        EXPECT_EQ(r.used, plan.matched.frame_index.size());
        EXPECT_EQ(r.outside_range, 4u);
        EXPECT_EQ(r.covered, covered);
        EXPECT_EQ(passes, bands.force ? 3 * 3 : 1);  // 128 rows in 3 bands, 256 columns in 3
        EXPECT_EQ(streamed.writes, gathered.writes);
        EXPECT_EQ(streamed.image.height, so.pano.height);
        EXPECT_TRUE(streamed.image.pixels == gathered.image.pixels) << "images differ";
      }
    }
  test::expectNoValidationMessages();
}

// An input that fails mid-stream ends the render with its own exception, the sink untouched;
// an input with no frame in the log writes nothing either.
TEST(StreamStitch, InputErrorsAndNoMatchedFramesWriteNothing) {
  UKFPANO_REQUIRE_GPU();
  const CameraModel cam = smallPinhole();
  const Rgba8Image world = sim::proceduralWorld(256);
  const auto R = test::hardOrientations(3);
  const FrameStack frames = test::framesOf(cam, world, R);
  const RotationLog log = logOf(R, frames.ts);
  const StitchOptions so{.pano = {128, 64}};
  for (auto& [name, renderer] : renderers()) {
    SCOPED_TRACE(name);
    Rows sink(so.pano.width);
    // The second batch fails (before its times, which repeat the first, are looked at).
    const OpenFrameBatches failing_second = [&]() -> FrameBatches {
      auto calls = std::make_shared<int>(0);
      return [&frames, calls]() -> FrameStack {
        if (++*calls == 2) throw std::runtime_error("decode failed at batch 2");
        return slice(frames, 0, 2);
      };
    };
    EXPECT_THROW(stitchStreamed(*renderer, failing_second, cam, log, {.stitch = so}, sink),
                 std::runtime_error);
    EXPECT_EQ(sink.writes, 0);
    int passes = 0;
    StitchOptions late = so;
    late.time_offset_s = -1000.0;  // every frame after the log
    const StreamedStitch r =
        stitchStreamed(*renderer, batchesOf(frames, 4, passes), cam, log, {.stitch = late}, sink);
    EXPECT_EQ(r.used, 0u);
    EXPECT_EQ(r.outside_range, frames.count());
    EXPECT_EQ(sink.writes, 0);
  }
  test::expectNoValidationMessages();
}

}  // namespace
}  // namespace ukfpano::render

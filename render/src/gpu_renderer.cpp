#include "ukfpano/render/gpu_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <span>
#include <tuple>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/parallel.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/render/composite_stage.hpp"
#include "ukfpano/render/detail/band_collapse.hpp"
#include "ukfpano/render/detail/binning.hpp"
#include "ukfpano/render/detail/compute_pipeline.hpp"
#include "ukfpano/render/multiband.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::render {

RenderStats& RenderStats::operator+=(const RenderStats& o) {
  bin_s += o.bin_s;
  upload_s += o.upload_s;
  gpu_s += o.gpu_s;
  readback_s += o.readback_s;
  samples += o.samples;
  batches += o.batches;
  return *this;
}

struct GpuRenderer::Impl {
  const VulkanContext& ctx;
  GpuRenderOptions options;
  FrameUpload upload;  ///< resolved: kHostVisible or kStaged
  CompositeStage stage;

  /// Kept between renders of the same sizes: repeated and streaming renders then touch
  /// memory that is already mapped (on a CPU device the first touch of fresh memory costs as
  /// much as the copy itself).
  struct Targets {
    std::array<std::uint32_t, 4> key{};
    Image out, accum;
    std::vector<Image> bands;  ///< multiband: one accumulator per level, finest first
    Buffer readback;
  };
  /// One batch's buffers. Staged: the host writes `staging`, the device copies it into
  /// `frames` (device-local); host-visible: the host writes `frames` itself. The tile lists and
  /// bindings of the batch in flight live here until its submission completes (`work`, last:
  /// destroyed first, it waits).
  struct Slot {
    Buffer staging, frames, rotations, tiles;
    Buffer band_rotations;           ///< multiband: the rotations with each pyramid's scale
    std::vector<Buffer> band_tiles;  ///< multiband: each level's tile lists
    /// band_frames_view: multiband, levels 1.. of the pyramids in `frames` (frames_view reads
    /// their level 0, the frames themselves).
    BufferViewHandle frames_view, band_frames_view, rotations_view, band_rotations_view, tiles_view;
    std::vector<BufferViewHandle> band_tiles_view;
    std::optional<CompositeStage::Bindings> bindings;
    std::vector<CompositeStage::Bindings> band_bindings;
    Submission work;
    void* uploadTarget() const { return staging.mapped ? staging.mapped : frames.mapped; }
  };
  struct FrameBuffers {
    std::array<std::uint32_t, 4> key{};
    std::vector<Slot> slots;  ///< one (host-visible) or two taking turns (staged)
  };
  std::optional<Targets> targets_cache;
  std::optional<FrameBuffers> frames_cache;
  std::optional<BandCollapse> collapse;  ///< multiband, created on first use
  bool accumulating = false;             ///< an accumulator is alive (they share the caches)

  /// bands: multiband's level count (0: feather or latest).
  Targets& targets(std::uint32_t W, std::uint32_t H, bool accumulate, int bands = 0) {
    const std::array<std::uint32_t, 4> key = {W, H, accumulate, std::uint32_t(bands)};
    if (targets_cache && targets_cache->key == key) return *targets_cache;
    targets_cache.reset();
    Targets r;
    r.key = key;
    // Multi-band: a float accumulator per level, its sets of sums stacked (bandSumSets; 16
    // bytes a sum, 5/3 of the panorama's pixels).
    for (int k = 0; k < bands; ++k)
      r.bands.push_back(
          ctx.createImage(VK_FORMAT_R32G32B32A32_SFLOAT, std::uint32_t(levelSize(int(W), k)),
                          std::uint32_t(bandSumSets(k) * levelSize(int(H), k)), 1,
                          VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT));
    r.out = ctx.createImage(VK_FORMAT_R8G8B8A8_UNORM, W, H, 1,
                            VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
    // A float accumulator only when frames come in several batches (16 bytes per pixel).
    r.accum = ctx.createImage(VK_FORMAT_R32G32B32A32_SFLOAT, accumulate ? W : 1, accumulate ? H : 1,
                              1, VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT);
    r.readback = ctx.createBuffer(VkDeviceSize(W) * H * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
    return targets_cache.emplace(std::move(r));
  }

  /// texels: per frame (w h, or a multiband pyramid's BandLayout::frame_texels).
  FrameBuffers& frameBuffers(std::uint32_t texels, std::uint32_t batch, bool multiband) {
    const std::array<std::uint32_t, 4> key = {texels, batch, multiband, 0};
    if (frames_cache && frames_cache->key == key) return *frames_cache;
    frames_cache.reset();
    FrameBuffers r;
    r.key = key;
    const bool staged = upload == FrameUpload::kStaged;
    const VkDeviceSize frame_bytes =
        VkDeviceSize(batch) * texels * (multiband ? sizeof(BandTexel) : 4);
    r.slots.resize(staged ? 2 : 1);
    for (Slot& slot : r.slots) {
      // Host-visible: one memcpy into the buffer the shader reads, no buffer-to-image copy (on
      // lavapipe that copy cost as much again).
      if (staged)
        slot.staging = ctx.createBuffer(frame_bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
      slot.frames = ctx.createBuffer(frame_bytes,
                                     VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
                                         (staged ? VK_BUFFER_USAGE_TRANSFER_DST_BIT : 0),
                                     !staged);
      slot.frames_view = ctx.createBufferView(slot.frames, VK_FORMAT_R8G8B8A8_UNORM);
      slot.rotations = ctx.createBuffer(VkDeviceSize(batch) * 3 * sizeof(glm::vec4),
                                        VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
      slot.rotations_view = ctx.createBufferView(slot.rotations, VK_FORMAT_R32G32B32A32_SFLOAT);
      if (!multiband) continue;
      slot.band_frames_view = ctx.createBufferView(slot.frames, VK_FORMAT_A2B10G10R10_UNORM_PACK32);
      slot.band_rotations = ctx.createBuffer(VkDeviceSize(batch) * 3 * sizeof(glm::vec4),
                                             VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
      slot.band_rotations_view =
          ctx.createBufferView(slot.band_rotations, VK_FORMAT_R32G32B32A32_SFLOAT);
    }
    return frames_cache.emplace(std::move(r));
  }

  static FrameUpload resolve(FrameUpload wanted, const VulkanContext& c) {
    if (wanted != FrameUpload::kAuto) return wanted;
    return c.hostVisibleDeviceLocalMemory() ? FrameUpload::kHostVisible : FrameUpload::kStaged;
  }

  Impl(const VulkanContext& c, GpuRenderOptions o)
      : ctx(c),
        options(o),
        upload(resolve(o.upload, c)),
        stage({c.physicalDevice(), c.device(), c.queueFamily()}, kStageBindings) {}

  /// Bindings alive at once: a multiband batch binds one per level, and the staged path keeps
  /// two batches' sets.
  static constexpr std::uint32_t kStageBindings = 2 * kMaxBands;

  BandCollapse& bandCollapse() {
    if (!collapse) collapse.emplace(ctx.device(), std::uint32_t(kMaxBands));
    return *collapse;
  }

  /// Frames per dispatch: the frame budget, the device's limit, the option, and no more than
  /// the frames expected (0: unknown).
  std::uint32_t batchSize(const CameraModel& camera, Blend blend, std::size_t expected) const {
    // Multi-band: a frame is its pyramid, about 4/3 of its texels at 4 bytes each.
    const bool multiband = blend == Blend::kMultiband;
    const std::uint64_t texels = multiband
                                     ? bandLayout(camera, 1).frame_texels
                                     : std::uint64_t(camera.width) * std::uint64_t(camera.height);
    const std::uint64_t frame_bytes = texels * (multiband ? sizeof(BandTexel) : 4);
    // Staged: two sets of buffers share the budget.
    const std::uint64_t budget =
        options.frame_budget_bytes / (upload == FrameUpload::kStaged ? 2 : 1);
    const std::uint64_t by_budget = std::max<std::uint64_t>(1, budget / frame_bytes);
    // maxFramesPerBatch counts texels: a pyramid is `texels` texels in one row.
    std::uint64_t n = std::min<std::uint64_t>(
        by_budget, multiband ? stage.maxFramesPerBatch(int(texels), 1)
                             : stage.maxFramesPerBatch(camera.width, camera.height));
    if (options.max_frames_per_batch) n = std::min<std::uint64_t>(n, options.max_frames_per_batch);
    if (expected) n = std::min<std::uint64_t>(n, expected);
    return std::uint32_t(std::max<std::uint64_t>(1, n));
  }
};

namespace {

/// Entry i's gain in a job (1 when the job has none).
glm::vec3 gainOf(const CompositeJob& job, std::size_t i) {
  return job.gain.empty() ? glm::vec3(1.0f) : job.gain[i];
}

/// Frames gathered into the renderer's batch buffer; a full buffer is dispatched when the next
/// frame arrives (as a middle batch: sums kept in the float accumulator), the last one at
/// finish() (sums normalised into the output), so a render that fits one batch needs no
/// accumulator.
class GpuAccumulator final : public FrameAccumulator {
 public:
  GpuAccumulator(GpuRenderer::Impl& gpu, const CompositeJob& shape, const Region& region,
                 std::size_t expected_frames, RenderStats* stats)
      : gpu_(gpu),
        shape_(shape),
        region_(region),
        stats_(stats ? stats : &local_stats_),
        multiband_(shape.blend == Blend::kMultiband),
        capacity_(gpu.batchSize(shape.camera, shape.blend, expected_frames)),
        expected_batches_(expected_frames ? (expected_frames + capacity_ - 1) / capacity_ : 0) {
    ensureValidGeometry(shape.pano, shape.camera, region);
    UKFPANO_ENSURE(region.width <= int(gpu.ctx.limits().maxImageDimension2D) &&
                   region.height <= int(gpu.ctx.limits().maxImageDimension2D));
    UKFPANO_ENSURE(!gpu.accumulating);
    gpu_.accumulating = true;
    shape_.frames = nullptr;
    shape_.frame_index.clear();
    shape_.R_world_cam.clear();
    shape_.gain.clear();
    if (multiband_) {
      // Contract: the collapse needs whole levels (the commands refuse multiband in bands).
      UKFPANO_ENSURE(region.x == 0 && region.y == 0 && region.width == shape.pano.width &&
                     region.height == shape.pano.height);
      layout_ = bandLayout(shape.camera, capacity_);
    }
    buffers_ = &gpu.frameBuffers(
        multiband_ ? std::uint32_t(layout_.frame_texels)
                   : std::uint32_t(shape.camera.width) * std::uint32_t(shape.camera.height),
        capacity_, multiband_);
  }
  ~GpuAccumulator() override {
    // Before the buffers and bindings the device may still be reading are reused or freed.
    for (GpuRenderer::Impl::Slot& slot : buffers_->slots) slot.work = {};
    gpu_.accumulating = false;
  }
  GpuAccumulator(const GpuAccumulator&) = delete;
  GpuAccumulator& operator=(const GpuAccumulator&) = delete;

  void add(const CompositeJob& batch) override {
    ensureValid(batch, region_);
    if (multiband_) return addPyramids(batch);
    const Stopwatch t0;
    const FrameStack& frames = *batch.frames;
    for (std::size_t i = 0; i < batch.size(); ++i) {
      if (pending_.size() == capacity_) {
        stats_->upload_s += t0.seconds();
        dispatch(false);
      }
      auto* dst = static_cast<std::uint8_t*>(slot().uploadTarget());
      std::memcpy(dst + pending_.size() * frames.frameBytes(), frames.frame(batch.frame_index[i]),
                  frames.frameBytes());
      pending_.push_back(batch.R_world_cam[i]);
      pending_gain_.push_back(gainOf(batch, i));
    }
    stats_->upload_s += t0.seconds();
  }

  Rgba8Image finish() override {
    Rgba8Image result(region_.width, region_.height);
    if (batches_ == 0 && pending_.empty()) {
      // No frame: nothing to dispatch, the background (binning still counted, as before).
      const Stopwatch t0;
      binFrames(shape_, region_);
      stats_->bin_s += t0.seconds();
      return result;
    }
    dispatch(true);
    for (GpuRenderer::Impl::Slot& s : buffers_->slots) complete(s);
    const Stopwatch t0;
    std::memcpy(result.pixels.data(), targets_->readback.mapped, result.pixels.size());
    stats_->readback_s += t0.seconds();
    return result;
  }

 private:
  GpuRenderer::Impl::Slot& slot() { return buffers_->slots[slot_]; }

  /// Waits for the slot's batch (staged path), counting the wait as GPU time, and reports it.
  void complete(GpuRenderer::Impl::Slot& s) {
    if (!s.work.pending()) return;
    const Stopwatch t0;
    s.work.wait();
    stats_->gpu_s += t0.seconds();
    ++completed_;
    if (gpu_.options.progress)
      gpu_.options.progress(completed_ * tiles_y_, totalBatches() * tiles_y_);
  }

  std::size_t totalBatches() const { return std::max<std::size_t>(expected_batches_, batches_); }

  /// Multi-band: each frame's pyramid built into the batch buffer (buildBandPyramid, the
  /// frames of a batch in parallel): levels 1.. compensated there, level 0 the frame as it is
  /// (the feather pass compensates it per sample).
  void addPyramids(const CompositeJob& batch) {
    Stopwatch t0;
    for (std::size_t i = 0; i < batch.size();) {
      if (pending_.size() == capacity_) {
        stats_->upload_s += t0.seconds();
        dispatch(false);
        t0.restart();
      }
      const std::size_t first = pending_.size();
      const std::size_t n = std::min<std::size_t>(capacity_ - first, batch.size() - i);
      auto* dst = static_cast<BandTexel*>(slot().uploadTarget());
      pending_band_scale_.resize(first + n);
      parallelFor(n, 0, [&](std::size_t j) {
        // 1 / gain as packRotations and the CPU reference compute it.
        const glm::vec3 inv = 1.0f / gainOf(batch, i + j);
        pending_band_scale_[first + j] =
            buildBandPyramid(batch.frames->frame(batch.frame_index[i + j]), batch.camera,
                             {batch.compensate, inv, batch.vignetting}, layout_, first + j, dst);
      });
      for (std::size_t j = 0; j < n; ++j) {
        pending_.push_back(batch.R_world_cam[i + j]);
        pending_gain_.push_back(gainOf(batch, i + j));
      }
      i += n;
    }
    stats_->upload_s += t0.seconds();
  }

  /// Multi-band: every level's pass over this batch into its accumulator; the last batch
  /// then collapses the levels into the output and reads it back.
  void dispatchBands(bool last) {
    const VulkanContext& ctx = gpu_.ctx;
    Stopwatch t0;
    const std::vector<glm::mat3> R = std::move(pending_);
    pending_.clear();
    GpuRenderer::Impl::Slot& s = slot();
    const auto count = std::uint32_t(R.size());
    const bool first = batches_ == 0;
    const int K = layout_.levels;
    if (first)
      targets_ =
          &gpu_.targets(std::uint32_t(region_.width), std::uint32_t(region_.height), false, K);
    // Level 0, a feather pass, reads the gains (compensating per sample); levels 1.. read the
    // pyramids' scales from the w of each entry's first rotation texel (shader interface).
    const std::vector<glm::vec3> gains = std::move(pending_gain_);
    pending_gain_.clear();
    const std::vector<glm::vec4> rot = packRotations(R, gains);
    std::memcpy(s.rotations.mapped, rot.data(), rot.size() * sizeof(glm::vec4));
    std::vector<glm::vec4> band_rot = packRotations(R);
    for (std::size_t k = 0; k < R.size(); ++k) band_rot[3 * k].w = pending_band_scale_[k];
    pending_band_scale_.clear();
    std::memcpy(s.band_rotations.mapped, band_rot.data(), band_rot.size() * sizeof(glm::vec4));
    s.band_bindings.clear();
    s.band_tiles_view.clear();
    s.band_tiles.clear();
    std::vector<StageParams> params;
    for (int k = 0; k < K; ++k) {
      CompositeJob level = shape_;
      level.pano = levelPanorama(shape_.pano, k);
      level.camera = marginCamera(shape_.camera, bandMargin(level.pano, shape_.camera, k));
      level.R_world_cam = R;
      level.frame_index.resize(R.size());
      const Region region = level.fullRegion();
      const TileBins bins = binFrames(level, region);
      stats_->samples += binnedSamples(bins, region);
      if (k == 0) tiles_y_ = std::uint32_t(bins.tiles_y);
      const std::vector<std::uint32_t> lists = tileLists(bins, 0, count);
      s.band_tiles.push_back(ctx.createBuffer(lists.size() * sizeof(std::uint32_t),
                                              VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true));
      std::memcpy(s.band_tiles.back().mapped, lists.data(), lists.size() * sizeof(std::uint32_t));
      s.band_tiles_view.push_back(ctx.createBufferView(s.band_tiles.back(), VK_FORMAT_R32_UINT));
      if (k == 0)
        params.push_back({shape_.pano, shape_.camera, Blend::kFeather, region, shape_.compensate,
                          shape_.vignetting});
      else
        params.push_back({level.pano,
                          shape_.camera,
                          Blend::kMultiband,
                          region,
                          false,
                          {},
                          k,
                          std::uint32_t(layout_.texel(k, 0))});
    }
    stats_->bin_s += t0.seconds();
    t0.restart();
    Image& out = targets_->out;
    for (int k = 0; k < K; ++k)
      s.band_bindings.push_back(
          gpu_.stage.bind({k == 0 ? s.frames_view.get() : s.band_frames_view.get(),
                           k == 0 ? s.rotations_view.get() : s.band_rotations_view.get(),
                           s.band_tiles_view[std::size_t(k)].get(),
                           targets_->bands[std::size_t(k)].view.get(), out.view.get()}));
    if (last) {
      std::vector<BandCollapse::Level> levels;
      for (int k = 0; k < K; ++k)
        levels.push_back({targets_->bands[std::size_t(k)].view.get(),
                          params[std::size_t(k)].region.width,
                          params[std::size_t(k)].region.height});
      gpu_.bandCollapse().bind(levels, out.view.get());
    }
    stats_->upload_s += t0.seconds();
    // The accumulators start at zero and every pass keeps them: the collapse reads them after
    // the last.
    const std::uint32_t flags =
        (first ? 0u : kLoadAccumulator) | kStoreAccumulator | kSkipEmptyTiles;
    const bool staged = gpu_.upload == FrameUpload::kStaged;
    // Level-major: each level's first `count` slots, wherever the batch ends.
    std::vector<VkBufferCopy> upload;
    for (int k = 0; k < K; ++k) {
      const VkDeviceSize offset = VkDeviceSize(layout_.texel(k, 0)) * sizeof(BandTexel);
      upload.push_back({offset, offset,
                        VkDeviceSize(count) * layout_.texels[std::size_t(k)] * sizeof(BandTexel)});
    }
    ++batches_;
    t0.restart();
    auto record = [&](VkCommandBuffer cmd) {
      if (staged) recordUpload(cmd, s, upload);
      if (first) {
        imageBarrier(cmd, out.image.get(), 1, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                     VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                     VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
        for (Image& band : targets_->bands) recordClear(cmd, band.image.get(), VkClearColorValue{});
      }
      for (int k = 0; k < K; ++k)
        gpu_.stage.record(cmd, s.band_bindings[std::size_t(k)], params[std::size_t(k)], flags);
      recordComputeToCompute(cmd);
      if (!last) return;
      gpu_.bandCollapse().record(cmd);
      recordReadback(cmd, out.image.get(), out.extent, targets_->readback.buffer.get());
    };
    ++stats_->batches;
    if (staged) {
      s.work = ctx.submit(record);
      stats_->upload_s += t0.seconds();  // recording and submitting
      slot_ = (slot_ + 1) % buffers_->slots.size();
      if (!last) complete(slot());
      return;
    }
    ctx.submitAndWait(record);
    stats_->gpu_s += t0.seconds();
    if (gpu_.options.progress)
      gpu_.options.progress(batches_ * tiles_y_, totalBatches() * tiles_y_);
  }

  void dispatch(bool last) {
    if (multiband_) return dispatchBands(last);
    const VulkanContext& ctx = gpu_.ctx;
    Stopwatch t0;
    CompositeJob sub = shape_;
    sub.R_world_cam = std::move(pending_);
    pending_.clear();
    const std::vector<glm::vec3> gains = std::move(pending_gain_);
    pending_gain_.clear();
    sub.frame_index.resize(sub.R_world_cam.size());
    const TileBins bins = binFrames(sub, region_);
    stats_->bin_s += t0.seconds();
    stats_->samples += binnedSamples(bins, region_);

    t0.restart();
    GpuRenderer::Impl::Slot& s = slot();
    const auto count = std::uint32_t(sub.R_world_cam.size());
    const auto W = std::uint32_t(region_.width), H = std::uint32_t(region_.height);
    const bool first = batches_ == 0;
    if (first) targets_ = &gpu_.targets(W, H, !last);
    const std::vector<glm::vec4> rot = packRotations(sub.R_world_cam, gains);
    std::memcpy(s.rotations.mapped, rot.data(), rot.size() * sizeof(glm::vec4));
    const std::vector<std::uint32_t> lists = tileLists(bins, 0, count);
    s.tiles_view = {};
    s.tiles = ctx.createBuffer(lists.size() * sizeof(std::uint32_t),
                               VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
    std::memcpy(s.tiles.mapped, lists.data(), lists.size() * sizeof(std::uint32_t));
    s.tiles_view = ctx.createBufferView(s.tiles, VK_FORMAT_R32_UINT);
    stats_->upload_s += t0.seconds();

    Image& out = targets_->out;
    Image& accum = targets_->accum;
    s.bindings = gpu_.stage.bind({s.frames_view.get(), s.rotations_view.get(), s.tiles_view.get(),
                                  accum.view.get(), out.view.get()});
    // Every batch but the last leaves the tiles it does not touch as they are: the accumulator,
    // cleared before the first, holds them (the first batch storing zeros into every tile it
    // missed cost as much as a full accumulator pass: 0.17 s at 4096 x 2048 on llvmpipe).
    const std::uint32_t flags = (first ? 0u : kLoadAccumulator) |
                                (last ? kStoreOutput : kStoreAccumulator | kSkipEmptyTiles);
    const StageParams params{shape_.pano, shape_.camera,     shape_.blend,
                             region_,     shape_.compensate, shape_.vignetting};
    tiles_y_ = std::uint32_t(bins.tiles_y);
    const GpuRenderOptions& options = gpu_.options;
    ++batches_;
    const std::size_t total_batches = totalBatches();
    const bool staged = gpu_.upload == FrameUpload::kStaged;
    const VkDeviceSize batch_bytes =
        VkDeviceSize(count) * shape_.camera.width * shape_.camera.height * 4;
    // Host-visible: with a progress callback, about ten submissions per batch, each waited
    // for. Staged: the whole batch in one submission, not waited for (the host goes on to
    // fill the other slot), reported when it completes.
    const std::uint32_t chunk_rows =
        options.progress && !staged ? std::max(1u, (tiles_y_ + 9) / 10) : tiles_y_;

    t0.restart();
    for (std::uint32_t row0 = 0; row0 < tiles_y_; row0 += chunk_rows) {
      const std::uint32_t rows = std::min(chunk_rows, tiles_y_ - row0);
      const bool first_chunk = row0 == 0, last_chunk = row0 + rows == tiles_y_;
      auto record = [&](VkCommandBuffer cmd) {
        if (staged) recordUpload(cmd, s, std::array{VkBufferCopy{0, 0, batch_bytes}});
        if (first && first_chunk) {
          imageBarrier(cmd, out.image.get(), 1, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                       VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
          if (last)
            imageBarrier(cmd, accum.image.get(), 1, VK_IMAGE_LAYOUT_UNDEFINED,
                         VK_IMAGE_LAYOUT_GENERAL, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
          else
            recordClear(cmd, accum.image.get(), VkClearColorValue{});
        }
        if (options.roofline)
          gpu_.stage.recordRoofline(cmd, *s.bindings, params, {0, 0, row0, rows});
        else
          gpu_.stage.record(cmd, *s.bindings, params, flags, 0, {0, 0, row0, rows});
        if (!last_chunk) return;  // later chunks write other pixels: no dependency
        if (last)
          recordReadback(cmd, out.image.get(), out.extent, targets_->readback.buffer.get());
        else
          recordComputeToCompute(cmd);
      };
      if (staged) {
        s.work = ctx.submit(record);
        continue;
      }
      ctx.submitAndWait(record);
      if (options.progress)
        options.progress((batches_ - 1) * tiles_y_ + row0 + rows, total_batches * tiles_y_);
    }
    ++stats_->batches;
    if (!staged) {
      stats_->gpu_s += t0.seconds();
      return;
    }
    stats_->upload_s += t0.seconds();  // recording and submitting
    // The next batch goes into the other slot once the device is done with it.
    slot_ = (slot_ + 1) % buffers_->slots.size();
    if (!last) complete(slot());
  }

  /// The accumulator to `value` (layout GENERAL), visible to the shader that follows.
  static void recordClear(VkCommandBuffer cmd, VkImage accum, const VkClearColorValue& value) {
    imageBarrier(cmd, accum, 1, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                 VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT,
                 VK_ACCESS_TRANSFER_WRITE_BIT);
    const VkImageSubresourceRange all{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCmdClearColorImage(cmd, accum, VK_IMAGE_LAYOUT_GENERAL, &value, 1, &all);
    imageBarrier(cmd, accum, 1, VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_GENERAL,
                 VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                 VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                 VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  }

  /// The staging buffer's `regions` into the device-local frame buffer, visible to the shader
  /// that follows.
  static void recordUpload(VkCommandBuffer cmd, const GpuRenderer::Impl::Slot& s,
                           std::span<const VkBufferCopy> regions) {
    vkCmdCopyBuffer(cmd, s.staging.buffer.get(), s.frames.buffer.get(),
                    std::uint32_t(regions.size()), regions.data());
    VkBufferMemoryBarrier barrier{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    barrier.srcQueueFamilyIndex = barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.buffer = s.frames.buffer.get();
    barrier.offset = 0;
    barrier.size = VK_WHOLE_SIZE;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         0, 0, nullptr, 1, &barrier, 0, nullptr);
  }

  GpuRenderer::Impl& gpu_;
  CompositeJob shape_;  ///< pano, camera, blend; no frames
  Region region_;
  RenderStats local_stats_;
  RenderStats* stats_;
  bool multiband_;
  std::uint32_t capacity_;
  BandLayout layout_;  ///< multiband: where each frame's pyramid lives in the batch buffer
  std::size_t expected_batches_;
  GpuRenderer::Impl::FrameBuffers* buffers_ = nullptr;
  GpuRenderer::Impl::Targets* targets_ = nullptr;
  std::vector<glm::mat3> pending_;         ///< rotations of the frames in the batch buffer
  std::vector<glm::vec3> pending_gain_;    ///< their gains (1 when the job has none)
  std::vector<float> pending_band_scale_;  ///< multiband: their pyramids' scales
  std::size_t batches_ = 0;                ///< dispatched so far
  std::size_t completed_ = 0;              ///< staged: batches whose submission completed
  std::size_t slot_ = 0;                   ///< the slot being filled
  std::uint32_t tiles_y_ = 0;              ///< tile rows of the region
};

}  // namespace

GpuRenderer::GpuRenderer(const VulkanContext& context, GpuRenderOptions options)
    : impl_(std::make_unique<Impl>(context, options)) {}
GpuRenderer::~GpuRenderer() = default;

std::string GpuRenderer::description() const {
  return "Vulkan on " + impl_->ctx.deviceName() + ", frames " + toString(impl_->upload);
}

FrameUpload GpuRenderer::upload() const { return impl_->upload; }

const VulkanContext* GpuRenderer::context() const { return &impl_->ctx; }

std::unique_ptr<FrameAccumulator> GpuRenderer::accumulate(const CompositeJob& shape,
                                                          const Region& region,
                                                          std::size_t expected_frames,
                                                          RenderStats* stats) {
  return std::make_unique<GpuAccumulator>(*impl_, shape, region, expected_frames, stats);
}

Rgba8Image GpuRenderer::render(const CompositeJob& job, const Region& region, RenderStats* stats) {
  ensureValid(job, region);
  const std::unique_ptr<FrameAccumulator> acc = accumulate(job, region, job.size(), stats);
  acc->add(job);
  return acc->finish();
}

}  // namespace ukfpano::render

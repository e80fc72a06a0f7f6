#include "ukfpano/render/gpu_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <tuple>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/core/stopwatch.hpp"
#include "ukfpano/render/composite_stage.hpp"
#include "ukfpano/render/detail/binning.hpp"
#include "ukfpano/render/detail/compute_pipeline.hpp"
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
    std::array<std::uint32_t, 3> key{};
    Image out, accum;
    Buffer readback;
  };
  /// One batch's buffers. Staged: the host writes `staging`, the device copies it into
  /// `frames` (device-local); host-visible: the host writes `frames` itself. The tile lists and
  /// bindings of the batch in flight live here until its submission completes (`work`, last:
  /// destroyed first, it waits).
  struct Slot {
    Buffer staging, frames, rotations, tiles;
    BufferViewHandle frames_view, rotations_view, tiles_view;
    std::optional<CompositeStage::Bindings> bindings;
    Submission work;
    void* uploadTarget() const { return staging.mapped ? staging.mapped : frames.mapped; }
  };
  struct FrameBuffers {
    std::array<std::uint32_t, 3> key{};
    std::vector<Slot> slots;  ///< one (host-visible) or two taking turns (staged)
  };
  std::optional<Targets> targets_cache;
  std::optional<FrameBuffers> frames_cache;
  bool accumulating = false;  ///< an accumulator is alive (they share the caches)

  Targets& targets(std::uint32_t W, std::uint32_t H, bool accumulate) {
    const std::array<std::uint32_t, 3> key = {W, H, accumulate};
    if (targets_cache && targets_cache->key == key) return *targets_cache;
    targets_cache.reset();
    Targets r;
    r.key = key;
    r.out = ctx.createImage(VK_FORMAT_R8G8B8A8_UNORM, W, H, 1,
                            VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
    // A float accumulator only when frames come in several batches (16 bytes per pixel).
    r.accum = ctx.createImage(VK_FORMAT_R32G32B32A32_SFLOAT, accumulate ? W : 1, accumulate ? H : 1,
                              1, VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT);
    r.readback = ctx.createBuffer(VkDeviceSize(W) * H * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
    return targets_cache.emplace(std::move(r));
  }

  FrameBuffers& frameBuffers(std::uint32_t fw, std::uint32_t fh, std::uint32_t batch) {
    const std::array<std::uint32_t, 3> key = {fw, fh, batch};
    if (frames_cache && frames_cache->key == key) return *frames_cache;
    frames_cache.reset();
    FrameBuffers r;
    r.key = key;
    const bool staged = upload == FrameUpload::kStaged;
    const VkDeviceSize frame_bytes = VkDeviceSize(batch) * fw * fh * 4;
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
        stage({c.physicalDevice(), c.device(), c.queueFamily()}) {}

  /// Frames per dispatch: the frame budget, the device's limit, the option, and no more than
  /// the frames expected (0: unknown).
  std::uint32_t batchSize(const CameraModel& camera, std::size_t expected) const {
    const std::uint64_t frame_bytes =
        std::uint64_t(camera.width) * std::uint64_t(camera.height) * 4;
    // Staged: two sets of buffers share the budget.
    const std::uint64_t budget =
        options.frame_budget_bytes / (upload == FrameUpload::kStaged ? 2 : 1);
    const std::uint64_t by_budget = std::max<std::uint64_t>(1, budget / frame_bytes);
    std::uint64_t n =
        std::min<std::uint64_t>(by_budget, stage.maxFramesPerBatch(camera.width, camera.height));
    if (options.max_frames_per_batch) n = std::min<std::uint64_t>(n, options.max_frames_per_batch);
    if (expected) n = std::min<std::uint64_t>(n, expected);
    return std::uint32_t(std::max<std::uint64_t>(1, n));
  }
};

namespace {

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
        capacity_(gpu.batchSize(shape.camera, expected_frames)),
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
    buffers_ = &gpu.frameBuffers(std::uint32_t(shape.camera.width),
                                 std::uint32_t(shape.camera.height), capacity_);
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
      pending_gain_.push_back(batch.gain.empty() ? glm::vec3(1.0f) : batch.gain[i]);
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

  void dispatch(bool last) {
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
        if (staged) recordUpload(cmd, s, batch_bytes);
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
            recordClear(cmd, accum.image.get());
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

  /// The accumulator to zero (layout GENERAL), visible to the shader that follows.
  static void recordClear(VkCommandBuffer cmd, VkImage accum) {
    imageBarrier(cmd, accum, 1, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_GENERAL,
                 VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT,
                 VK_ACCESS_TRANSFER_WRITE_BIT);
    const VkClearColorValue zero{};
    const VkImageSubresourceRange all{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCmdClearColorImage(cmd, accum, VK_IMAGE_LAYOUT_GENERAL, &zero, 1, &all);
    imageBarrier(cmd, accum, 1, VK_IMAGE_LAYOUT_GENERAL, VK_IMAGE_LAYOUT_GENERAL,
                 VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                 VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                 VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  }

  /// The staged batch from the staging buffer into the device-local frames, visible to the
  /// shader that follows.
  static void recordUpload(VkCommandBuffer cmd, const GpuRenderer::Impl::Slot& s,
                           VkDeviceSize bytes) {
    const VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cmd, s.staging.buffer.get(), s.frames.buffer.get(), 1, &region);
    VkBufferMemoryBarrier barrier{VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    barrier.srcQueueFamilyIndex = barrier.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    barrier.buffer = s.frames.buffer.get();
    barrier.offset = 0;
    barrier.size = bytes;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         0, 0, nullptr, 1, &barrier, 0, nullptr);
  }

  GpuRenderer::Impl& gpu_;
  CompositeJob shape_;  ///< pano, camera, blend; no frames
  Region region_;
  RenderStats local_stats_;
  RenderStats* stats_;
  std::uint32_t capacity_;
  std::size_t expected_batches_;
  GpuRenderer::Impl::FrameBuffers* buffers_ = nullptr;
  GpuRenderer::Impl::Targets* targets_ = nullptr;
  std::vector<glm::mat3> pending_;       ///< rotations of the frames in the batch buffer
  std::vector<glm::vec3> pending_gain_;  ///< their gains (1 when the job has none)
  std::size_t batches_ = 0;              ///< dispatched so far
  std::size_t completed_ = 0;            ///< staged: batches whose submission completed
  std::size_t slot_ = 0;                 ///< the slot being filled
  std::uint32_t tiles_y_ = 0;            ///< tile rows of the region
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

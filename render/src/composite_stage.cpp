#include "ukfpano/render/composite_stage.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <utility>

#include "composite_spv.h"
#include "ukfpano/core/ensure.hpp"
#include "ukfpano/render/detail/compute_pipeline.hpp"
#include "ukfpano/render/multiband.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::render {
namespace {

constexpr std::array kBindings = {
    VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
    VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE,
    VK_DESCRIPTOR_TYPE_STORAGE_IMAGE};

/// Mirrors `Push` in shaders/composite.comp (std430 push-constant layout).
struct CompositePush {
  float camera[4];
  float lens_k[4];  ///< fisheye k1..k4; radtan k1, k2, p1, p2
  float lens_l[2];  ///< radtan k3; CameraModel::limit
  float pano_size[2];
  float frame_size[2];
  std::int32_t region_origin[2];
  std::int32_t region_size[2];
  float tan_lat_max;
  std::uint32_t flags;
  std::uint32_t tiles_x;
  std::uint32_t entry_base;
  std::uint32_t tile_row_base;
  std::uint32_t tile_col_base;
  float vignetting[4];      ///< a, b, c, vignettingScale(camera); kPhotometric only
  std::uint32_t band_base;  ///< kBlend 2: first texel of the level (slot 0)
  std::uint32_t band_size;  ///< kBlend 2: level frame width | height << 16
  float band_margin;        ///< kBlend 2: samples this far outside the frame (frame pixels)
};
static_assert(sizeof(CompositePush) == 124);

CompositePush makePush(const StageParams& s) {
  CompositePush p{};
  p.camera[0] = s.camera.fx;
  p.camera[1] = s.camera.fy;
  p.camera[2] = s.camera.cx;
  p.camera[3] = s.camera.cy;
  for (int i = 0; i < 4; ++i) p.lens_k[i] = s.camera.distortion[std::size_t(i)];
  p.lens_l[0] = s.camera.distortion[4];
  p.lens_l[1] = s.camera.limit;
  p.pano_size[0] = float(s.pano.width);
  p.pano_size[1] = float(s.pano.height);
  p.frame_size[0] = float(s.camera.width);
  p.frame_size[1] = float(s.camera.height);
  p.region_origin[0] = s.region.x;
  p.region_origin[1] = s.region.y;
  p.region_size[0] = s.region.width;
  p.region_size[1] = s.region.height;
  p.tan_lat_max = std::tan(s.pano.lat_max_rad);
  p.tiles_x = std::uint32_t((s.region.width + kTileWidth - 1) / kTileWidth);
  p.vignetting[0] = s.vignetting.a;
  p.vignetting[1] = s.vignetting.b;
  p.vignetting[2] = s.vignetting.c;
  p.vignetting[3] = vignettingScale(s.camera);
  if (s.blend == Blend::kMultiband) {
    const BandLayout layout = bandLayout(s.camera, 1);
    // Level 0 is a feather pass (render/multiband.hpp).
    UKFPANO_ENSURE(s.band_level >= 1 && s.band_level < layout.levels && !s.photometric);
    const glm::ivec2 size = layout.size[std::size_t(s.band_level)];
    p.band_base = s.band_base;
    p.band_size = std::uint32_t(size.x) | (std::uint32_t(size.y) << 16);
    p.band_margin = bandMargin(s.pano, s.camera, s.band_level);
  }
  return p;
}

void requireFormat(VkPhysicalDevice physical, VkFormat format, VkFormatFeatureFlags buffer,
                   VkFormatFeatureFlags image, const char* what) {
  VkFormatProperties props{};
  vkGetPhysicalDeviceFormatProperties(physical, format, &props);
  if ((props.bufferFeatures & buffer) != buffer || (props.optimalTilingFeatures & image) != image)
    throw VulkanError(std::string("CompositeStage: ") + what, VK_ERROR_FORMAT_NOT_SUPPORTED);
}

}  // namespace

TileBins planTiles(const StageParams& params, std::span<const glm::mat3> R_world_cam) {
  CompositeJob job;
  job.pano = params.pano;
  job.camera = params.camera;
  job.blend = params.blend;
  job.R_world_cam.assign(R_world_cam.begin(), R_world_cam.end());
  job.frame_index.resize(R_world_cam.size());  // binning reads only the count
  return binFrames(job, params.region);
}

std::vector<std::uint32_t> tileLists(const TileBins& bins, std::uint32_t begin, std::uint32_t end) {
  const std::size_t tiles = bins.tileCount();
  std::vector<std::uint32_t> out(tiles + 1);
  for (std::size_t t = 0; t < tiles; ++t) {
    out[t] = std::uint32_t(out.size());
    for (std::uint32_t e = bins.offsets[t]; e < bins.offsets[t + 1]; ++e)
      if (bins.entries[e] >= begin && bins.entries[e] < end) out.push_back(bins.entries[e]);
  }
  out[tiles] = std::uint32_t(out.size());
  return out;
}

std::vector<glm::vec4> packRotations(std::span<const glm::mat3> R_world_cam) {
  std::vector<glm::vec4> out;
  out.reserve(3 * R_world_cam.size());
  // Row r of R_cam_world is column r of R_world_cam (glm indexes columns).
  for (const glm::mat3& R : R_world_cam)
    for (int r = 0; r < 3; ++r) out.emplace_back(R[r], 0.0f);
  return out;
}

std::vector<glm::vec4> packRotations(std::span<const glm::mat3> R_world_cam,
                                     std::span<const glm::vec3> gains) {
  UKFPANO_ENSURE(gains.empty() || gains.size() == R_world_cam.size());
  std::vector<glm::vec4> out = packRotations(R_world_cam);
  for (std::size_t k = 0; k < R_world_cam.size(); ++k) {
    // The CPU reference computes the same 1 / gain (cpu_renderer.cpp, inverseGains).
    const glm::vec3 inv = gains.empty() ? glm::vec3(1.0f) : 1.0f / gains[k];
    for (int r = 0; r < 3; ++r) out[3 * k + std::size_t(r)].w = inv[r];
  }
  return out;
}

struct CompositeStage::Layout {
  ComputePipeline pipeline;
};

CompositeStage::Bindings::Bindings(Bindings&& o) noexcept
    : device_(o.device_), pool_(o.pool_), set_(std::exchange(o.set_, VK_NULL_HANDLE)) {}

CompositeStage::Bindings& CompositeStage::Bindings::operator=(Bindings&& o) noexcept {
  if (this != &o) {
    release();
    device_ = o.device_;
    pool_ = o.pool_;
    set_ = std::exchange(o.set_, VK_NULL_HANDLE);
  }
  return *this;
}

CompositeStage::Bindings::~Bindings() { release(); }

void CompositeStage::Bindings::release() {
  if (set_ != VK_NULL_HANDLE) vkFreeDescriptorSets(device_, pool_, 1, &set_);
  set_ = VK_NULL_HANDLE;
}

CompositeStage::CompositeStage(const StageDevice& device, std::uint32_t max_bindings)
    : device_(device) {
  UKFPANO_ENSURE(device.device != VK_NULL_HANDLE && device.physical_device != VK_NULL_HANDLE);
  UKFPANO_ENSURE(max_bindings > 0);
  std::uint32_t families = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(device.physical_device, &families, nullptr);
  std::vector<VkQueueFamilyProperties> props(families);
  vkGetPhysicalDeviceQueueFamilyProperties(device.physical_device, &families, props.data());
  UKFPANO_ENSURE(device.queue_family < families &&
                 (props[device.queue_family].queueFlags & VK_QUEUE_COMPUTE_BIT));
  VkPhysicalDeviceProperties properties{};
  vkGetPhysicalDeviceProperties(device.physical_device, &properties);
  limits_ = properties.limits;
  const VkPhysicalDevice pd = device.physical_device;
  requireFormat(pd, VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT,
                VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT, "R8G8B8A8_UNORM frames and output");
  requireFormat(pd, VK_FORMAT_R32G32B32A32_SFLOAT, VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT,
                VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT,
                "R32G32B32A32_SFLOAT rotations and accumulator");
  requireFormat(pd, VK_FORMAT_R32_UINT, VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT, 0,
                "R32_UINT tile lists");
  layout_ = std::make_unique<Layout>(Layout{makeComputeLayout(
      device.device, composite_spv, kBindings, sizeof(CompositePush), max_bindings)});
}

CompositeStage::~CompositeStage() = default;

CompositeStage::Bindings CompositeStage::bind(const StageResources& r) const {
  UKFPANO_ENSURE(r.frames && r.rotations && r.tiles && r.accumulator && r.output);
  const ComputePipeline& p = layout_->pipeline;
  Bindings b(device_.device, p.pool.get(), allocateSet(device_.device, p));
  VkDescriptorImageInfo accum_info{VK_NULL_HANDLE, r.accumulator, VK_IMAGE_LAYOUT_GENERAL};
  VkDescriptorImageInfo out_info{VK_NULL_HANDLE, r.output, VK_IMAGE_LAYOUT_GENERAL};
  std::vector<VkWriteDescriptorSet> w = descriptorWrites(p, b.get());
  w[0].pTexelBufferView = &r.frames;
  w[1].pTexelBufferView = &r.rotations;
  w[2].pTexelBufferView = &r.tiles;
  w[3].pImageInfo = &accum_info;
  w[4].pImageInfo = &out_info;
  vkUpdateDescriptorSets(device_.device, std::uint32_t(w.size()), w.data(), 0, nullptr);
  return b;
}

VkPipeline CompositeStage::pipeline(const StageParams& s, bool roofline) {
  // The band weight's exponent is a specialization constant: one pipeline per multiband level.
  const int squarings = s.blend == Blend::kMultiband ? bandSquarings(s.band_level) : 0;
  const auto key =
      std::tuple{s.pano.projection, s.camera.kind, s.blend, roofline, s.photometric, squarings};
  auto it = pipelines_.find(key);
  if (it == pipelines_.end()) {
    if (s.blend == Blend::kMultiband)
      requireFormat(device_.physical_device, VK_FORMAT_A2B10G10R10_UNORM_PACK32,
                    VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT, 0,
                    "A2B10G10R10_UNORM_PACK32 frame pyramids (multiband)");
    const std::array<std::uint32_t, 8> constants = {std::uint32_t(s.pano.projection),
                                                    std::uint32_t(s.camera.kind),
                                                    std::uint32_t(s.blend),
                                                    kTileWidth / 8,
                                                    kTileHeight / 4,
                                                    roofline ? 1u : 0u,
                                                    s.photometric ? 1u : 0u,
                                                    std::bit_cast<std::uint32_t>(squarings)};
    it = pipelines_.emplace(key, specialize(device_.device, layout_->pipeline, constants)).first;
  }
  return it->second.get();
}

void CompositeStage::record(VkCommandBuffer cmd, const Bindings& bindings,
                            const StageParams& params, std::uint32_t flags,
                            std::uint32_t first_frame, TileRange tiles) {
  UKFPANO_ENSURE((flags & ~std::uint32_t(kLoadAccumulator | kStoreAccumulator | kStoreOutput |
                                         kSkipEmptyTiles)) == 0 &&
                 (flags & (kStoreAccumulator | kStoreOutput)) != 0);
  dispatch(cmd, pipeline(params, false), bindings, params, flags, first_frame, tiles);
}

void CompositeStage::recordRoofline(VkCommandBuffer cmd, const Bindings& bindings,
                                    const StageParams& params, TileRange tiles) {
  dispatch(cmd, pipeline(params, true), bindings, params, kStoreOutput, 0, tiles);
}

void CompositeStage::dispatch(VkCommandBuffer cmd, VkPipeline pipe, const Bindings& bindings,
                              const StageParams& params, std::uint32_t flags,
                              std::uint32_t first_frame, TileRange tiles) const {
  UKFPANO_ENSURE(bindings.get() != VK_NULL_HANDLE);
  ensureValidGeometry(params.pano, params.camera, params.region);
  CompositePush push = makePush(params);
  const auto tiles_y = std::uint32_t((params.region.height + kTileHeight - 1) / kTileHeight);
  if (tiles.cols == 0) tiles.col0 = 0, tiles.cols = push.tiles_x;
  if (tiles.rows == 0) tiles.row0 = 0, tiles.rows = tiles_y;
  UKFPANO_ENSURE(tiles.col0 + tiles.cols <= push.tiles_x && tiles.row0 + tiles.rows <= tiles_y);
  push.flags = flags;
  push.entry_base = first_frame;
  push.tile_col_base = tiles.col0;
  push.tile_row_base = tiles.row0;
  const VkPipelineLayout layout = layout_->pipeline.layout.get();
  const VkDescriptorSet set = bindings.get();
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipe);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout, 0, 1, &set, 0, nullptr);
  vkCmdPushConstants(cmd, layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof push, &push);
  vkCmdDispatch(cmd, tiles.cols, tiles.rows, 1);
}

std::uint64_t CompositeStage::maxFramesPerBatch(int frame_width, int frame_height) const {
  UKFPANO_ENSURE(frame_width > 0 && frame_height > 0);
  const std::uint64_t texels = std::uint64_t(frame_width) * std::uint64_t(frame_height);
  // The rotation buffer (3 texels per frame) is never the tighter bound for frames of 2+ texels.
  return limits_.maxTexelBufferElements / texels;
}

void recordComputeToCompute(VkCommandBuffer cmd) {
  VkMemoryBarrier next{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  next.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  next.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &next, 0, nullptr, 0, nullptr);
}

}  // namespace ukfpano::render

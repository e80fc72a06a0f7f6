#pragma once
/// ukfpano::render (Vulkan, glm): the stitching facade over the GPU renderer and the CPU reference,
/// the streaming Panorama, and CompositeStage for use inside your own Vulkan pipeline.
#include "ukfpano/render/composite.hpp"
#include "ukfpano/render/composite_stage.hpp"
#include "ukfpano/render/cpu_renderer.hpp"
#include "ukfpano/render/frame_rotations.hpp"
#include "ukfpano/render/geometry.hpp"
#include "ukfpano/render/gpu_renderer.hpp"
#include "ukfpano/render/multiband.hpp"
#include "ukfpano/render/panorama.hpp"
#include "ukfpano/render/photometric.hpp"
#include "ukfpano/render/prefilter.hpp"
#include "ukfpano/render/renderer.hpp"
#include "ukfpano/render/stitch.hpp"
#include "ukfpano/render/stream_stitch.hpp"
#include "ukfpano/render/vulkan_context.hpp"
#include "ukfpano/render/vulkan_error.hpp"

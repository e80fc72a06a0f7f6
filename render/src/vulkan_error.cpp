#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::render {

VulkanError::VulkanError(const std::string& call, VkResult result)
    : std::runtime_error(call + " failed: " + resultString(result)), result_(result) {}

const char* resultString(VkResult r) {
  switch (r) {
#define UKFPANO_CASE(x) \
  case x:               \
    return #x;
    UKFPANO_CASE(VK_SUCCESS)
    UKFPANO_CASE(VK_NOT_READY)
    UKFPANO_CASE(VK_TIMEOUT)
    UKFPANO_CASE(VK_INCOMPLETE)
    UKFPANO_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    UKFPANO_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    UKFPANO_CASE(VK_ERROR_INITIALIZATION_FAILED)
    UKFPANO_CASE(VK_ERROR_DEVICE_LOST)
    UKFPANO_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    UKFPANO_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    UKFPANO_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    UKFPANO_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    UKFPANO_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    UKFPANO_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    UKFPANO_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    UKFPANO_CASE(VK_ERROR_FRAGMENTED_POOL)
    UKFPANO_CASE(VK_ERROR_UNKNOWN)
    UKFPANO_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef UKFPANO_CASE
    default:
      return "unrecognised VkResult";
  }
}

}  // namespace ukfpano::render

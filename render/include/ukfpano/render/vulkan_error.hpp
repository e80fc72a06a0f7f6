#pragma once
/// The one checked path for Vulkan results: every call that returns a VkResult goes through
/// check(), which throws VulkanError naming the call and the result.
#include <vulkan/vulkan.h>

#include <stdexcept>
#include <string>

namespace ukfpano::render {

class VulkanError : public std::runtime_error {
 public:
  VulkanError(const std::string& call, VkResult result);
  VkResult result() const { return result_; }

 private:
  VkResult result_;
};

/// No usable Vulkan device (no loader, no driver, or --device out of range).
class NoVulkanDevice : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

const char* resultString(VkResult r);

inline void check(VkResult r, const char* call) {
  if (r != VK_SUCCESS) throw VulkanError(call, r);
}

}  // namespace ukfpano::render

#pragma once
/// Headless Vulkan: instance, one physical device, one compute queue, no window system.
#include <vulkan/vulkan.h>

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "ukfpano/render/detail/vk_handle.hpp"

namespace ukfpano::render {

struct ContextOptions {
  /// Index into the loader's device list (`ukfpano devices`); default: the best device with a
  /// compute queue (discrete > integrated > virtual > CPU, e.g. lavapipe). The loader's own
  /// VK_DRIVER_FILES override decides which drivers are listed at all.
  std::optional<int> device_index;
  /// Khronos validation layer plus a messenger that records every warning and error.
  bool validation = false;
};

/// A buffer with its own memory; `mapped` is set for host-visible buffers (persistently mapped).
struct Buffer {
  BufferHandle buffer;
  MemoryHandle memory;
  void* mapped = nullptr;
  VkDeviceSize size = 0;
};

/// A 2-D (array) image with its own memory and a view of all layers.
struct Image {
  ImageHandle image;
  MemoryHandle memory;
  ImageViewHandle view;
  VkExtent3D extent{};
  std::uint32_t layers = 1;
};

class VulkanContext {
 public:
  explicit VulkanContext(const ContextOptions& options = {});
  ~VulkanContext();
  VulkanContext(const VulkanContext&) = delete;
  VulkanContext& operator=(const VulkanContext&) = delete;

  /// "NAME (TYPE, Vulkan X.Y.Z)" of every device the loader lists, in index order.
  static std::vector<std::string> listDevices();

  VkDevice device() const { return device_.get(); }
  VkPhysicalDevice physicalDevice() const { return physical_; }
  std::uint32_t queueFamily() const { return queue_family_; }
  const std::string& deviceName() const { return device_name_; }
  const VkPhysicalDeviceLimits& limits() const { return properties_.limits; }

  /// Validation messages so far (empty unless options.validation).
  std::vector<std::string> validationMessages() const;

  Buffer createBuffer(VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible) const;
  Image createImage(VkFormat format, std::uint32_t width, std::uint32_t height,
                    std::uint32_t layers, VkImageUsageFlags usage) const;
  BufferViewHandle createBufferView(const Buffer& buffer, VkFormat format) const;

  /// Records commands into a one-time command buffer, submits it and waits for completion.
  void submitAndWait(const std::function<void(VkCommandBuffer)>& record) const;

 private:
  std::uint32_t memoryType(std::uint32_t type_bits, VkMemoryPropertyFlags wanted) const;
  MemoryHandle allocate(const VkMemoryRequirements& req, VkMemoryPropertyFlags wanted) const;

  struct InstanceDeleter {
    void operator()(VkInstance i) const { vkDestroyInstance(i, nullptr); }
  };
  struct DeviceDeleter {
    void operator()(VkDevice d) const { vkDestroyDevice(d, nullptr); }
  };
  struct Messages;
  class Messenger;

  // Declaration order is destruction order reversed: pool, device, messenger, instance.
  std::unique_ptr<Messages> messages_;
  std::unique_ptr<VkInstance_T, InstanceDeleter> instance_;
  std::unique_ptr<Messenger> messenger_;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkPhysicalDeviceProperties properties_{};
  VkPhysicalDeviceMemoryProperties memory_{};
  std::string device_name_;
  std::uint32_t queue_family_ = 0;
  std::unique_ptr<VkDevice_T, DeviceDeleter> device_;
  VkQueue queue_ = VK_NULL_HANDLE;
  CommandPoolHandle command_pool_;
};

}  // namespace ukfpano::render

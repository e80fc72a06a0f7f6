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

class VulkanContext;

/// A submitted command buffer and its fence: wait() blocks until the device has executed it;
/// the destructor waits too, so whatever the commands read stays alive until then (declare a
/// Submission after the buffers it uses).
class Submission {
 public:
  Submission() = default;
  Submission(Submission&& o) noexcept;
  Submission& operator=(Submission&& o) noexcept;
  Submission(const Submission&) = delete;
  Submission& operator=(const Submission&) = delete;
  ~Submission();
  /// Throws VulkanError when the wait fails; a second call returns at once.
  void wait();
  bool pending() const { return cmd_ != VK_NULL_HANDLE; }

 private:
  friend class VulkanContext;
  void release() noexcept;
  VkDevice device_ = VK_NULL_HANDLE;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  FenceHandle fence_;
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
  /// The same without waiting: the host goes on while the device works (one thread submits).
  Submission submit(const std::function<void(VkCommandBuffer)>& record) const;

  /// Whether some memory type is both device-local and host-visible (integrated GPUs, CPU
  /// devices such as lavapipe, discrete GPUs with a resizable BAR): the host can then write
  /// what the shader reads. Where not, device-local data goes through a staging buffer.
  bool hostVisibleDeviceLocalMemory() const;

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

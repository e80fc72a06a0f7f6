#include "ukfpano/render/vulkan_context.hpp"

#include <algorithm>
#include <cstring>

#include "ukfpano/core/ensure.hpp"
#include "ukfpano/render/vulkan_error.hpp"

namespace ukfpano::render {
namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

const char* typeName(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return "discrete GPU";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return "integrated GPU";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return "virtual GPU";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return "CPU";
    default:
      return "other";
  }
}

int preference(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return 1;
    default:
      return 0;
  }
}

std::optional<std::uint32_t> computeQueueFamily(VkPhysicalDevice d) {
  std::uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(d, &n, nullptr);
  std::vector<VkQueueFamilyProperties> families(n);
  vkGetPhysicalDeviceQueueFamilyProperties(d, &n, families.data());
  for (std::uint32_t i = 0; i < n; ++i)
    if (families[i].queueFlags & VK_QUEUE_COMPUTE_BIT) return i;
  return std::nullopt;
}

bool layerAvailable(const char* name) {
  std::uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  return std::any_of(layers.begin(), layers.end(), [&](const VkLayerProperties& l) {
    return std::strcmp(l.layerName, name) == 0;
  });
}

struct InstanceForListing {
  VkInstance instance = VK_NULL_HANDLE;
  ~InstanceForListing() {
    if (instance) vkDestroyInstance(instance, nullptr);
  }
};

VkResult makeInstance(bool validation, VkInstance* out) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "ukfpano";
  app.apiVersion = VK_API_VERSION_1_1;
  VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  info.pApplicationInfo = &app;
  const char* ext = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
  if (validation) {
    info.enabledLayerCount = 1;
    info.ppEnabledLayerNames = &kValidationLayer;
    info.enabledExtensionCount = 1;
    info.ppEnabledExtensionNames = &ext;
  }
  return vkCreateInstance(&info, nullptr, out);
}

std::vector<VkPhysicalDevice> physicalDevices(VkInstance instance) {
  std::uint32_t n = 0;
  check(vkEnumeratePhysicalDevices(instance, &n, nullptr), "vkEnumeratePhysicalDevices");
  std::vector<VkPhysicalDevice> devices(n);
  check(vkEnumeratePhysicalDevices(instance, &n, devices.data()), "vkEnumeratePhysicalDevices");
  return devices;
}

std::string describe(VkPhysicalDevice d) {
  VkPhysicalDeviceProperties p;
  vkGetPhysicalDeviceProperties(d, &p);
  return std::string(p.deviceName) + " (" + typeName(p.deviceType) + ", Vulkan " +
         std::to_string(VK_API_VERSION_MAJOR(p.apiVersion)) + "." +
         std::to_string(VK_API_VERSION_MINOR(p.apiVersion)) + "." +
         std::to_string(VK_API_VERSION_PATCH(p.apiVersion)) + ")";
}

constexpr const char* kNoDeviceHelp =
    "install a Vulkan driver (Debian: mesa-vulkan-drivers provides lavapipe, the CPU driver), "
    "check VK_DRIVER_FILES, or use --cpu for the reference renderer";

}  // namespace

struct VulkanContext::Messages {
  mutable std::mutex mutex;
  std::vector<std::string> list;
};

class VulkanContext::Messenger {
 public:
  Messenger(VkInstance instance, Messages* sink) : instance_(instance) {
    VkDebugUtilsMessengerCreateInfoEXT info{
        VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    info.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                           VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    info.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    info.pfnUserCallback = &Messenger::callback;
    info.pUserData = sink;
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkCreateDebugUtilsMessengerEXT"));
    if (!create)
      throw VulkanError("vkGetInstanceProcAddr(vkCreateDebugUtilsMessengerEXT)",
                        VK_ERROR_EXTENSION_NOT_PRESENT);
    check(create(instance, &info, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
  }
  ~Messenger() {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
  }
  Messenger(const Messenger&) = delete;
  Messenger& operator=(const Messenger&) = delete;

 private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL callback(VkDebugUtilsMessageSeverityFlagBitsEXT,
                                                 VkDebugUtilsMessageTypeFlagsEXT,
                                                 const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                 void* user) {
    auto* sink = static_cast<Messages*>(user);
    std::lock_guard lock(sink->mutex);
    sink->list.emplace_back(data->pMessage ? data->pMessage : "(no message)");
    return VK_FALSE;
  }
  VkInstance instance_;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
};

std::vector<std::string> VulkanContext::listDevices() {
  InstanceForListing inst;
  if (makeInstance(false, &inst.instance) != VK_SUCCESS) return {};
  std::vector<std::string> out;
  for (VkPhysicalDevice d : physicalDevices(inst.instance)) out.push_back(describe(d));
  return out;
}

VulkanContext::VulkanContext(const ContextOptions& options)
    : messages_(std::make_unique<Messages>()) {
  if (options.validation && !layerAvailable(kValidationLayer))
    throw VulkanError("vkCreateInstance (validation requested but " +
                          std::string(kValidationLayer) +
                          " is not installed; Debian: vulkan-validationlayers)",
                      VK_ERROR_LAYER_NOT_PRESENT);
  VkInstance instance = VK_NULL_HANDLE;
  const VkResult r = makeInstance(options.validation, &instance);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw NoVulkanDevice(std::string("no Vulkan driver found: ") + kNoDeviceHelp);
  check(r, "vkCreateInstance");
  instance_.reset(instance);
  if (options.validation) messenger_ = std::make_unique<Messenger>(instance, messages_.get());

  const std::vector<VkPhysicalDevice> devices = physicalDevices(instance);
  if (devices.empty())
    throw NoVulkanDevice(std::string("no Vulkan device found: ") + kNoDeviceHelp);
  if (options.device_index) {
    if (*options.device_index < 0 || std::size_t(*options.device_index) >= devices.size())
      throw NoVulkanDevice("--device " + std::to_string(*options.device_index) +
                           " is out of range: " + std::to_string(devices.size()) +
                           " device(s) listed (see `ukfpano devices`)");
    physical_ = devices[std::size_t(*options.device_index)];
    if (!computeQueueFamily(physical_))
      throw NoVulkanDevice(describe(physical_) + " has no compute queue");
  } else {
    int best = -1;
    for (VkPhysicalDevice d : devices) {
      VkPhysicalDeviceProperties p;
      vkGetPhysicalDeviceProperties(d, &p);
      if (computeQueueFamily(d) && preference(p.deviceType) > best) {
        best = preference(p.deviceType);
        physical_ = d;
      }
    }
    if (!physical_)
      throw NoVulkanDevice(std::string("no Vulkan device with a compute queue: ") + kNoDeviceHelp);
  }
  vkGetPhysicalDeviceProperties(physical_, &properties_);
  vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
  device_name_ = describe(physical_);
  queue_family_ = *computeQueueFamily(physical_);

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo queue{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  queue.queueFamilyIndex = queue_family_;
  queue.queueCount = 1;
  queue.pQueuePriorities = &priority;
  VkDeviceCreateInfo info{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
  info.queueCreateInfoCount = 1;
  info.pQueueCreateInfos = &queue;
  VkDevice device = VK_NULL_HANDLE;
  check(vkCreateDevice(physical_, &info, nullptr, &device), "vkCreateDevice");
  device_.reset(device);
  vkGetDeviceQueue(device, queue_family_, 0, &queue_);

  VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pool.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
  pool.queueFamilyIndex = queue_family_;
  VkCommandPool p = VK_NULL_HANDLE;
  check(vkCreateCommandPool(device, &pool, nullptr, &p), "vkCreateCommandPool");
  command_pool_ = CommandPoolHandle(device, p);
}

VulkanContext::~VulkanContext() {
  if (device_) vkDeviceWaitIdle(device_.get());
}

std::vector<std::string> VulkanContext::validationMessages() const {
  std::lock_guard lock(messages_->mutex);
  return messages_->list;
}

std::uint32_t VulkanContext::memoryType(std::uint32_t type_bits,
                                        VkMemoryPropertyFlags wanted) const {
  for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (memory_.memoryTypes[i].propertyFlags & wanted) == wanted)
      return i;
  throw VulkanError("vkAllocateMemory (no memory type with the wanted properties)",
                    VK_ERROR_OUT_OF_DEVICE_MEMORY);
}

MemoryHandle VulkanContext::allocate(const VkMemoryRequirements& req,
                                     VkMemoryPropertyFlags wanted) const {
  VkMemoryAllocateInfo info{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  info.allocationSize = req.size;
  info.memoryTypeIndex = memoryType(req.memoryTypeBits, wanted);
  VkDeviceMemory m = VK_NULL_HANDLE;
  check(vkAllocateMemory(device(), &info, nullptr, &m), "vkAllocateMemory");
  return MemoryHandle(device(), m);
}

Buffer VulkanContext::createBuffer(VkDeviceSize size, VkBufferUsageFlags usage,
                                   bool host_visible) const {
  UKFPANO_ENSURE(size > 0);
  Buffer b;
  b.size = size;
  VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  info.size = size;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer handle = VK_NULL_HANDLE;
  check(vkCreateBuffer(device(), &info, nullptr, &handle), "vkCreateBuffer");
  b.buffer = BufferHandle(device(), handle);
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device(), handle, &req);
  b.memory = allocate(
      req, host_visible ? VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT
                        : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  check(vkBindBufferMemory(device(), handle, b.memory.get(), 0), "vkBindBufferMemory");
  if (host_visible)
    check(vkMapMemory(device(), b.memory.get(), 0, VK_WHOLE_SIZE, 0, &b.mapped), "vkMapMemory");
  return b;
}

Image VulkanContext::createImage(VkFormat format, std::uint32_t width, std::uint32_t height,
                                 std::uint32_t layers, VkImageUsageFlags usage) const {
  Image img;
  img.extent = {width, height, 1};
  img.layers = layers;
  VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = img.extent;
  info.mipLevels = 1;
  info.arrayLayers = layers;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VkImage handle = VK_NULL_HANDLE;
  check(vkCreateImage(device(), &info, nullptr, &handle), "vkCreateImage");
  img.image = ImageHandle(device(), handle);
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device(), handle, &req);
  img.memory = allocate(req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  check(vkBindImageMemory(device(), handle, img.memory.get(), 0), "vkBindImageMemory");
  VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  view.image = handle;
  view.viewType = layers > 1 ? VK_IMAGE_VIEW_TYPE_2D_ARRAY : VK_IMAGE_VIEW_TYPE_2D;
  view.format = format;
  view.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, layers};
  VkImageView v = VK_NULL_HANDLE;
  check(vkCreateImageView(device(), &view, nullptr, &v), "vkCreateImageView");
  img.view = ImageViewHandle(device(), v);
  return img;
}

BufferViewHandle VulkanContext::createBufferView(const Buffer& buffer, VkFormat format) const {
  VkBufferViewCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  info.buffer = buffer.buffer.get();
  info.format = format;
  info.range = VK_WHOLE_SIZE;
  VkBufferView v = VK_NULL_HANDLE;
  check(vkCreateBufferView(device(), &info, nullptr, &v), "vkCreateBufferView");
  return BufferViewHandle(device(), v);
}

Submission::Submission(Submission&& o) noexcept
    : device_(o.device_), pool_(o.pool_), cmd_(o.cmd_), fence_(std::move(o.fence_)) {
  o.cmd_ = VK_NULL_HANDLE;
}

Submission& Submission::operator=(Submission&& o) noexcept {
  if (this != &o) {
    release();
    device_ = o.device_;
    pool_ = o.pool_;
    cmd_ = o.cmd_;
    fence_ = std::move(o.fence_);
    o.cmd_ = VK_NULL_HANDLE;
  }
  return *this;
}

Submission::~Submission() { release(); }

void Submission::release() noexcept {
  if (cmd_ == VK_NULL_HANDLE) return;
  // A destructor cannot throw: a failed wait (device lost) still frees the command buffer.
  VkFence f = fence_.get();
  vkWaitForFences(device_, 1, &f, VK_TRUE, UINT64_MAX);
  vkFreeCommandBuffers(device_, pool_, 1, &cmd_);
  cmd_ = VK_NULL_HANDLE;
}

void Submission::wait() {
  if (cmd_ == VK_NULL_HANDLE) return;
  VkFence f = fence_.get();
  check(vkWaitForFences(device_, 1, &f, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  vkFreeCommandBuffers(device_, pool_, 1, &cmd_);
  cmd_ = VK_NULL_HANDLE;
}

void VulkanContext::submitAndWait(const std::function<void(VkCommandBuffer)>& record) const {
  submit(record).wait();
}

Submission VulkanContext::submit(const std::function<void(VkCommandBuffer)>& record) const {
  VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  alloc.commandPool = command_pool_.get();
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  Submission s;
  s.device_ = device();
  s.pool_ = command_pool_.get();
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  check(vkAllocateCommandBuffers(device(), &alloc, &cmd), "vkAllocateCommandBuffers");
  struct Freer {  // until the submission owns it
    VkDevice d;
    VkCommandPool p;
    VkCommandBuffer c;
    ~Freer() {
      if (c != VK_NULL_HANDLE) vkFreeCommandBuffers(d, p, 1, &c);
    }
  } freer{device(), command_pool_.get(), cmd};
  VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  check(vkBeginCommandBuffer(cmd, &begin), "vkBeginCommandBuffer");
  record(cmd);
  check(vkEndCommandBuffer(cmd), "vkEndCommandBuffer");
  VkFenceCreateInfo fence_info{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence f = VK_NULL_HANDLE;
  check(vkCreateFence(device(), &fence_info, nullptr, &f), "vkCreateFence");
  FenceHandle fence(device(), f);
  VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &cmd;
  check(vkQueueSubmit(queue_, 1, &submit, f), "vkQueueSubmit");
  s.cmd_ = cmd;
  s.fence_ = std::move(fence);
  freer.c = VK_NULL_HANDLE;
  return s;
}

bool VulkanContext::hostVisibleDeviceLocalMemory() const {
  constexpr VkMemoryPropertyFlags kBoth =
      VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
  for (std::uint32_t i = 0; i < memory_.memoryTypeCount; ++i)
    if ((memory_.memoryTypes[i].propertyFlags & kBoth) == kBoth) return true;
  return false;
}

}  // namespace ukfpano::render

#pragma once
// Shader modules from embedded SPIR-V, the few pipelines the renderer needs, and the small objects around
// them. Every make_* returns an owner (owned.h), so a throw between two of them leaks nothing.
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <span>
#include <vector>

#include "engine/vk/owned.h"

namespace engine::vk {

ShaderModule make_shader(VkDevice device, const uint32_t* code, std::size_t bytes);

// A descriptor set layout whose binding i holds one descriptor of types[i], for `stages`.
DescriptorSetLayout make_layout(VkDevice device, std::span<const VkDescriptorType> types, VkShaderStageFlags stages);

// A pipeline layout with one set layout (or none) and one push-constant range of `push_bytes`.
PipelineLayout make_pipeline_layout(VkDevice device, VkDescriptorSetLayout set, uint32_t push_bytes,
                                    VkShaderStageFlags push_stages);

// `constants`: values of the shader's specialization constants 0, 1, ... (32-bit each).
Pipeline make_compute_pipeline(VkDevice device, VkPipelineLayout layout, const uint32_t* code, std::size_t bytes,
                               std::initializer_list<uint32_t> constants = {});

DescriptorPool make_descriptor_pool(VkDevice device, std::span<const VkDescriptorPoolSize> sizes, uint32_t max_sets,
                                    VkDescriptorPoolCreateFlags flags = 0);
QueryPool make_timestamp_pool(VkDevice device, uint32_t count);  // reset from the host, ready to write
Fence make_fence(VkDevice device, bool signalled);
Semaphore make_semaphore(VkDevice device);
ImageView make_image_view(VkDevice device, VkImage image, VkFormat format, VkImageAspectFlags aspect);
BufferView make_buffer_view(VkDevice device, VkBuffer buffer, VkFormat format);  // the whole buffer
Framebuffer make_framebuffer(VkDevice device, VkRenderPass pass, std::initializer_list<VkImageView> attachments,
                             VkExtent2D extent);

struct VertexBinding {
  uint32_t stride;
  VkFormat format;
};

struct GraphicsPipelineDesc {
  VkRenderPass render_pass = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkShaderModule vertex = VK_NULL_HANDLE, fragment = VK_NULL_HANDLE;
  std::vector<VertexBinding> bindings;  // binding i feeds location i
  VkPolygonMode polygon_mode = VK_POLYGON_MODE_FILL;
  bool depth_bias = false;  // pushes filled triangles back so that lines drawn over them win
  VkCompareOp depth_compare = VK_COMPARE_OP_LESS;
};

Pipeline make_graphics_pipeline(VkDevice device, const GraphicsPipelineDesc& desc);

// The classic render pass both targets use (and Dear ImGui 1.86's backend needs): one colour attachment,
// cleared, stored, ending in `colour_final_layout`; one D32 depth attachment, cleared, not stored; one
// subpass; dependencies that order it after earlier attachment writes and transfers and before a copy.
// `load_colour`: the colour attachment is kept instead (COLOR_ATTACHMENT_OPTIMAL on entry): a frame whose
// image the compute raster filled. The two are compatible, so one pipeline serves both.
inline constexpr VkFormat depth_format = VK_FORMAT_D32_SFLOAT;
RenderPass make_render_pass(VkDevice device, VkFormat colour_format, VkImageLayout colour_final_layout, bool load_colour = false);

}  // namespace engine::vk

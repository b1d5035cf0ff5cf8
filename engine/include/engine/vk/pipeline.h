#pragma once
// Shader modules from embedded SPIR-V, and the few pipelines the renderer needs.
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace engine::vk {

VkShaderModule make_shader(VkDevice device, const uint32_t* code, std::size_t bytes);

// A descriptor set layout of `count` storage buffers at bindings 0..count-1, for `stages`.
VkDescriptorSetLayout make_storage_layout(VkDevice device, uint32_t count, VkShaderStageFlags stages);

// A pipeline layout with one set layout (or none) and one push-constant range of `push_bytes`.
VkPipelineLayout make_pipeline_layout(VkDevice device, VkDescriptorSetLayout set, uint32_t push_bytes,
                                      VkShaderStageFlags push_stages);

VkPipeline make_compute_pipeline(VkDevice device, VkPipelineLayout layout, const uint32_t* code, std::size_t bytes);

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
  bool depth_bias = false;              // pushes filled triangles back so that lines drawn over them win
  VkCompareOp depth_compare = VK_COMPARE_OP_LESS;
};

VkPipeline make_graphics_pipeline(VkDevice device, const GraphicsPipelineDesc& desc);

// The classic render pass both targets use (and Dear ImGui 1.86's backend needs): one colour attachment,
// cleared, stored, ending in `colour_final_layout`; one D32 depth attachment, cleared, not stored; one
// subpass; dependencies that order it after earlier attachment writes and transfers and before a copy.
inline constexpr VkFormat depth_format = VK_FORMAT_D32_SFLOAT;
VkRenderPass make_render_pass(VkDevice device, VkFormat colour_format, VkImageLayout colour_final_layout);

}  // namespace engine::vk

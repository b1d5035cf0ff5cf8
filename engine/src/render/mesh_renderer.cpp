#include "engine/render/mesh_renderer.h"

#include <vector>

#include "engine/vk/barrier.h"
#include "engine/vk/check.h"
#include "engine/vk/pipeline.h"
#include "mesh_frag.spv.h"
#include "mesh_vert.spv.h"
#include "normals_comp.spv.h"
#include "pick_comp.spv.h"
#include "pick_resolve_comp.spv.h"

namespace engine {

namespace {

struct Binding {
  uint32_t index;  // a *_BINDING_* name of shared.h
  VkBuffer buffer;
};

void write_storage_set(VkDevice device, VkDescriptorSet set, std::initializer_list<Binding> bindings) {
  std::vector<VkDescriptorBufferInfo> infos;
  for (const Binding& b : bindings) infos.push_back({b.buffer, 0, VK_WHOLE_SIZE});
  std::vector<VkWriteDescriptorSet> writes;
  for (std::size_t i = 0; i < infos.size(); ++i) {
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = set;
    w.dstBinding = bindings.begin()[i].index;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w.pBufferInfo = &infos[i];
    writes.push_back(w);
  }
  vkUpdateDescriptorSets(device, static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);
}

VkDescriptorSet allocate_set(VkDevice device, VkDescriptorPool pool, VkDescriptorSetLayout layout) {
  VkDescriptorSetAllocateInfo info{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  info.descriptorPool = pool;
  info.descriptorSetCount = 1;
  info.pSetLayouts = &layout;
  VkDescriptorSet set;
  VK_CHECK(vkAllocateDescriptorSets(device, &info, &set));
  return set;
}

constexpr vk::Scope compute_write{VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT};

}  // namespace

MeshRenderer::MeshRenderer(const vk::Context& ctx, VkRenderPass render_pass, const arap::Mesh& mesh)
    : ctx_(ctx), vertex_count_(mesh.vertex_count()), triangle_count_(mesh.triangle_count()) {
  VkDevice device = ctx.device();
  const auto n = static_cast<std::size_t>(vertex_count_), m = static_cast<std::size_t>(triangle_count_);
  // Static data: triangles, and each vertex's incident triangles (CSR) for the normals gather.
  std::vector<uint32_t> tris(3 * m), offsets(n + 1, 0), incident(3 * m);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) {
      tris[3 * f + static_cast<std::size_t>(k)] = static_cast<uint32_t>(mesh.triangles(static_cast<Eigen::Index>(f), k));
      ++offsets[tris[3 * f + static_cast<std::size_t>(k)] + 1];
    }
  for (std::size_t v = 0; v < n; ++v) offsets[v + 1] += offsets[v];
  std::vector<uint32_t> fill(offsets.begin(), offsets.end() - 1);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k) incident[fill[tris[3 * f + static_cast<std::size_t>(k)]]++] = static_cast<uint32_t>(f);
  triangles_ =
      vk::upload_buffer(ctx, tris.data(), tris.size() * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  offsets_ = vk::upload_buffer(ctx, offsets.data(), offsets.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
  incident_ = vk::upload_buffer(ctx, incident.data(), incident.size() * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);

  normals_layout_ = vk::make_storage_layout(device, NORMALS_BINDINGS, VK_SHADER_STAGE_COMPUTE_BIT);
  pick_layout_ = vk::make_storage_layout(device, PICK_BINDINGS, VK_SHADER_STAGE_COMPUTE_BIT);
  resolve_layout_ = vk::make_storage_layout(device, RESOLVE_BINDINGS, VK_SHADER_STAGE_COMPUTE_BIT);
  pool_ = vk::make_descriptor_pool(
      device, {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, (NORMALS_BINDINGS + PICK_BINDINGS + RESOLVE_BINDINGS) * frames_in_flight}},
      3 * frames_in_flight);

  for (Frame& fr : frames_) {
    fr.positions = vk::Buffer(ctx, n * 12, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    fr.flags = vk::Buffer(ctx, n * 4, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, true);
    fr.normals = vk::Buffer(
        ctx, n * 16, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
        false);
    fr.nearest = vk::Buffer(ctx, 8, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
    fr.pick_result = vk::Buffer(ctx, sizeof(gpu::PickResult), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::fill_n(fr.flags.as<uint32_t>(), n, 0u);
    *fr.pick_result.as<gpu::PickResult>() = {};
    fr.normals_set = allocate_set(device, pool_, normals_layout_);
    fr.pick_set = allocate_set(device, pool_, pick_layout_);
    fr.resolve_set = allocate_set(device, pool_, resolve_layout_);
    write_storage_set(device, fr.normals_set,
                      {{NORMALS_BINDING_POSITIONS, fr.positions.handle()},
                       {NORMALS_BINDING_TRIANGLES, triangles_.handle()},
                       {NORMALS_BINDING_OFFSETS, offsets_.handle()},
                       {NORMALS_BINDING_INCIDENT, incident_.handle()},
                       {NORMALS_BINDING_NORMALS, fr.normals.handle()}});
    write_storage_set(device, fr.pick_set,
                      {{PICK_BINDING_POSITIONS, fr.positions.handle()},
                       {PICK_BINDING_TRIANGLES, triangles_.handle()},
                       {PICK_BINDING_NEAREST, fr.nearest.handle()}});
    write_storage_set(device, fr.resolve_set,
                      {{RESOLVE_BINDING_POSITIONS, fr.positions.handle()},
                       {RESOLVE_BINDING_TRIANGLES, triangles_.handle()},
                       {RESOLVE_BINDING_NEAREST, fr.nearest.handle()},
                       {RESOLVE_BINDING_RESULT, fr.pick_result.handle()}});
    set_positions(static_cast<int>(&fr - frames_.data()), mesh.positions);
  }

  normals_pipeline_layout_ =
      vk::make_pipeline_layout(device, normals_layout_, sizeof(gpu::NormalsConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  pick_pipeline_layout_ = vk::make_pipeline_layout(device, pick_layout_, sizeof(gpu::PickConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  resolve_pipeline_layout_ =
      vk::make_pipeline_layout(device, resolve_layout_, sizeof(gpu::PickConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  normals_pipeline_ = vk::make_compute_pipeline(device, normals_pipeline_layout_, normals_comp_spv, sizeof normals_comp_spv);
  pick_pipeline_ = vk::make_compute_pipeline(device, pick_pipeline_layout_, pick_comp_spv, sizeof pick_comp_spv);
  resolve_pipeline_ =
      vk::make_compute_pipeline(device, resolve_pipeline_layout_, pick_resolve_comp_spv, sizeof pick_resolve_comp_spv);

  draw_layout_ = vk::make_pipeline_layout(device, VK_NULL_HANDLE, sizeof(gpu::DrawConstants),
                                          VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT);
  const vk::ShaderModule vert = vk::make_shader(device, mesh_vert_spv, sizeof mesh_vert_spv);
  const vk::ShaderModule frag = vk::make_shader(device, mesh_frag_spv, sizeof mesh_frag_spv);
  vk::GraphicsPipelineDesc desc;
  desc.render_pass = render_pass;
  desc.layout = draw_layout_;
  desc.vertex = vert;
  desc.fragment = frag;
  desc.bindings.resize(3);
  desc.bindings[MESH_INPUT_POSITION] = {12, VK_FORMAT_R32G32B32_SFLOAT};
  desc.bindings[MESH_INPUT_NORMAL] = {16, VK_FORMAT_R32G32B32A32_SFLOAT};
  desc.bindings[MESH_INPUT_FLAGS] = {4, VK_FORMAT_R32_UINT};
  desc.depth_bias = true;
  fill_pipeline_ = vk::make_graphics_pipeline(device, desc);
  desc.polygon_mode = VK_POLYGON_MODE_LINE;
  desc.depth_bias = false;
  desc.depth_compare = VK_COMPARE_OP_LESS_OR_EQUAL;
  wire_pipeline_ = vk::make_graphics_pipeline(device, desc);
  queries_ = vk::make_timestamp_pool(device, QUERIES_PER_FRAME * frames_in_flight);
}

MeshRenderer::~MeshRenderer() { vkDeviceWaitIdle(ctx_.device()); }  // the owners release the rest

void MeshRenderer::set_positions(int f, const arap::Positions& p) const {
  float* out = positions(f);
  for (Eigen::Index v = 0; v < p.rows(); ++v)
    for (int k = 0; k < 3; ++k) out[3 * v + k] = static_cast<float>(p(v, k));
}

void MeshRenderer::record_compute(VkCommandBuffer cmd, int f) const {
  const Frame& fr = frames_[static_cast<std::size_t>(f)];
  const uint32_t q = static_cast<uint32_t>(QUERIES_PER_FRAME * f);
  vkCmdResetQueryPool(cmd, queries_, q, QUERIES_PER_FRAME);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, q + QUERY_NORMALS_BEGIN);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, normals_pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, normals_pipeline_layout_, 0, 1, &fr.normals_set, 0, nullptr);
  const gpu::NormalsConstants pc{static_cast<uint32_t>(vertex_count_), 0, 0, 0};
  vkCmdPushConstants(cmd, normals_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, (static_cast<uint32_t>(vertex_count_) + NORMALS_GROUP - 1) / NORMALS_GROUP, 1, 1);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_NORMALS_END);
  vk::buffer_barrier(cmd, fr.normals.handle(), compute_write,
                     {VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                      VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_SHADER_READ_BIT});
  // Until a pick is recorded, its two timestamps mark the same instant. (The overlay's are written by
  // record_overlay_*, inside the render pass, where a query cannot be reset again.)
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_PICK_BEGIN);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_PICK_END);
}

void MeshRenderer::record_pick(VkCommandBuffer cmd, int f, const Ray& ray, bool timed) const {
  const Frame& fr = frames_[static_cast<std::size_t>(f)];
  const uint32_t q = static_cast<uint32_t>(QUERIES_PER_FRAME * f);
  if (timed) {
    vkCmdResetQueryPool(cmd, queries_, q + QUERY_PICK_BEGIN, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, q + QUERY_PICK_BEGIN);
  }
  vkCmdFillBuffer(cmd, fr.nearest.handle(), 0, 8, 0xffffffffu);
  vk::buffer_barrier(cmd, fr.nearest.handle(), {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT});
  gpu::PickConstants pc{};
  pc.origin = glm::vec4(glm::vec3(ray.origin), 1.0f);
  pc.direction = glm::vec4(glm::vec3(ray.direction), 0.0f);
  pc.triangle_count = static_cast<uint32_t>(triangle_count_);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pick_pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pick_pipeline_layout_, 0, 1, &fr.pick_set, 0, nullptr);
  vkCmdPushConstants(cmd, pick_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, (static_cast<uint32_t>(triangle_count_) + PICK_GROUP - 1) / PICK_GROUP, 1, 1);
  vk::buffer_barrier(cmd, fr.nearest.handle(), compute_write, {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT});
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, resolve_pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, resolve_pipeline_layout_, 0, 1, &fr.resolve_set, 0, nullptr);
  vkCmdPushConstants(cmd, resolve_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, 1, 1, 1);
  vk::buffer_barrier(cmd, fr.pick_result.handle(), compute_write, {VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT});
  if (timed) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_PICK_END);
}

void MeshRenderer::record_draw(VkCommandBuffer cmd, int f, const DrawSettings& s) const {
  const Frame& fr = frames_[static_cast<std::size_t>(f)];
  const uint32_t q = static_cast<uint32_t>(QUERIES_PER_FRAME * f);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, q + QUERY_MESH_BEGIN);
  VkBuffer buffers[3];
  buffers[MESH_INPUT_POSITION] = fr.positions.handle();
  buffers[MESH_INPUT_NORMAL] = fr.normals.handle();
  buffers[MESH_INPUT_FLAGS] = fr.flags.handle();
  const VkDeviceSize offsets[3] = {0, 0, 0};
  vkCmdBindVertexBuffers(cmd, 0, 3, buffers, offsets);
  vkCmdBindIndexBuffer(cmd, triangles_.handle(), 0, VK_INDEX_TYPE_UINT32);
  gpu::DrawConstants pc{};
  pc.view_projection = s.view_projection;
  pc.eye = glm::vec4(s.eye, 1.0f);
  pc.base_colour = glm::vec4(s.colour, 1.0f);
  const VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, fill_pipeline_);
  vkCmdPushConstants(cmd, draw_layout_, stages, 0, sizeof pc, &pc);
  vkCmdDrawIndexed(cmd, static_cast<uint32_t>(3 * triangle_count_), 1, 0, 0, 0);
  if (s.wireframe) {
    pc.base_colour = glm::vec4(s.wire_colour, 0.0f);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, wire_pipeline_);
    vkCmdPushConstants(cmd, draw_layout_, stages, 0, sizeof pc, &pc);
    vkCmdDrawIndexed(cmd, static_cast<uint32_t>(3 * triangle_count_), 1, 0, 0, 0);
  }
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, q + QUERY_MESH_END);
}

std::vector<glm::vec4> MeshRenderer::download_normals(int f) const {
  const vk::Buffer& normals = frames_[static_cast<std::size_t>(f)].normals;
  vk::Buffer staging(ctx_, normals.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  ctx_.immediate_submit([&](VkCommandBuffer cmd) {
    const VkBufferCopy region{0, 0, normals.size()};
    vkCmdCopyBuffer(cmd, normals.handle(), staging.handle(), 1, &region);
  });
  const auto* data = staging.as<glm::vec4>();
  return std::vector<glm::vec4>(data, data + vertex_count_);
}

void MeshRenderer::record_overlay_begin(VkCommandBuffer cmd, int f) const {
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_,
                      static_cast<uint32_t>(QUERIES_PER_FRAME * f) + QUERY_OVERLAY_BEGIN);
}

void MeshRenderer::record_overlay_end(VkCommandBuffer cmd, int f) const {
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_,
                      static_cast<uint32_t>(QUERIES_PER_FRAME * f) + QUERY_OVERLAY_END);
}

PassTimes MeshRenderer::pass_times(int f) const {
  uint64_t t[QUERIES_PER_FRAME] = {};
  const auto first = static_cast<uint32_t>(QUERIES_PER_FRAME * f);
  // Every pass but the overlay writes its pair in each frame (an unrecorded pick marks one instant).
  constexpr uint32_t always = QUERY_OVERLAY_BEGIN;
  if (vkGetQueryPoolResults(ctx_.device(), queries_, first, always, always * sizeof(uint64_t), t, sizeof(uint64_t),
                            VK_QUERY_RESULT_64_BIT) != VK_SUCCESS)
    return {};
  const double period = ctx_.properties().limits.timestampPeriod * 1e-6;  // ns per tick -> ms
  const auto span = [&](int begin, int end) { return static_cast<double>(t[end] - t[begin]) * period; };
  PassTimes times{span(QUERY_NORMALS_BEGIN, QUERY_NORMALS_END), span(QUERY_MESH_BEGIN, QUERY_MESH_END),
                  span(QUERY_PICK_BEGIN, QUERY_PICK_END), 0.0};
  // The overlay pair exists only in frames that drew one.
  if (vkGetQueryPoolResults(ctx_.device(), queries_, first + QUERY_OVERLAY_BEGIN, 2, 2 * sizeof(uint64_t),
                            t + QUERY_OVERLAY_BEGIN, sizeof(uint64_t), VK_QUERY_RESULT_64_BIT) == VK_SUCCESS)
    times.overlay_ms = span(QUERY_OVERLAY_BEGIN, QUERY_OVERLAY_END);
  return times;
}

}  // namespace engine

#include "engine/render/mesh_renderer.h"

#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/packing.hpp>
#include <algorithm>
#include <array>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/render/normal_fans.h"
#include "engine/vk/barrier.h"
#include "engine/vk/check.h"
#include "engine/vk/pipeline.h"
#include "mesh_faces_frag.spv.h"
#include "mesh_textured_frag.spv.h"
#include "mesh_textured_vert.spv.h"
#include "mesh_frag.spv.h"
#include "mesh_vert.spv.h"
#include "normals_comp.spv.h"
#include "pick_comp.spv.h"
#include "pick_resolve_comp.spv.h"
#include "project_comp.spv.h"
#include "raster_comp.spv.h"
#include "raster_large_comp.spv.h"
#include "raster_thin_comp.spv.h"
#include "shade_comp.spv.h"
#include "tiles_comp.spv.h"

namespace engine {

namespace {

// Each set's descriptor type per binding (shared.h's names), as its shaders declare them: texel buffers
// (texelFetch) for what the hot passes read, storage texel buffers (imageStore) for what they write,
// storage buffers for atomics, indirect arguments and the passes that run once a frame.
constexpr VkDescriptorType storage = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, texels = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER,
                           image = VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, sampled = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER;
constexpr std::array<VkDescriptorType, NORMALS_BINDINGS> normals_types{texels, texels, texels, image};
constexpr std::array<VkDescriptorType, PICK_BINDINGS> pick_types{storage, storage, storage};
constexpr std::array<VkDescriptorType, RESOLVE_BINDINGS> resolve_types{storage, storage, storage, storage};
constexpr std::array<VkDescriptorType, PROJECT_BINDINGS> project_types{texels, image, image};
constexpr std::array<VkDescriptorType, RASTER_BINDINGS> raster_types{texels,  texels,  texels,  storage, storage,
                                                                     storage, storage, storage, texels};
constexpr std::array<VkDescriptorType, SHADE_BINDINGS> shade_types{texels,  texels, texels, texels, texels, image,
                                                                   texels,  storage, texels, texels, sampled};
constexpr std::array<VkDescriptorType, DRAW_BINDINGS> draw_types{texels};
constexpr std::array<VkDescriptorType, TEXTURED_BINDINGS> textured_types{texels, texels, texels, texels, texels, texels, sampled};

// One descriptor: a buffer for a storage-buffer binding, a view for a texel-buffer one, an image view and
// a sampler for a sampled image.
struct Binding {
  uint32_t index;  // a *_BINDING_* name of shared.h
  VkBuffer buffer;
  VkBufferView view = VK_NULL_HANDLE;
  VkImageView image_view = VK_NULL_HANDLE;
  VkSampler sampler = VK_NULL_HANDLE;
};

void write_set(VkDevice device, VkDescriptorSet set, std::span<const VkDescriptorType> types,
               std::initializer_list<Binding> bindings) {
  std::vector<VkDescriptorBufferInfo> infos(bindings.size());
  std::vector<VkDescriptorImageInfo> images(bindings.size());
  std::vector<VkWriteDescriptorSet> writes;
  for (std::size_t i = 0; i < bindings.size(); ++i) {
    const Binding& b = bindings.begin()[i];
    VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstSet = set;
    w.dstBinding = b.index;
    w.descriptorCount = 1;
    w.descriptorType = types[b.index];
    infos[i] = {b.buffer, 0, VK_WHOLE_SIZE};
    images[i] = {b.sampler, b.image_view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
    if (w.descriptorType == storage)
      w.pBufferInfo = &infos[i];
    else if (w.descriptorType == sampled)
      w.pImageInfo = &images[i];
    else
      w.pTexelBufferView = &b.view;
    writes.push_back(w);
  }
  vkUpdateDescriptorSets(device, static_cast<uint32_t>(writes.size()), writes.data(), 0, nullptr);
}

// The pool for `sets` of each layout.
vk::DescriptorPool make_pool(VkDevice device, std::initializer_list<std::pair<std::span<const VkDescriptorType>, uint32_t>> sets) {
  std::vector<VkDescriptorPoolSize> sizes{{storage, 0}, {texels, 0}, {image, 0}, {sampled, 0}};
  uint32_t count = 0;
  for (const auto& [types, n] : sets) {
    count += n;
    for (VkDescriptorType t : types)
      for (VkDescriptorPoolSize& s : sizes)
        if (s.type == t) s.descriptorCount += n;
  }
  return vk::make_descriptor_pool(device, sizes, count);
}

// The compute raster reads vertices and triangles as three-component texels, which Vulkan leaves optional.
void require_texel_formats(const vk::Context& ctx, std::size_t elements) {
  for (VkFormat format : {VK_FORMAT_R32G32B32_SFLOAT, VK_FORMAT_R32G32B32_UINT}) {
    VkFormatProperties p;
    vkGetPhysicalDeviceFormatProperties(ctx.physical_device(), format, &p);
    if (!(p.bufferFeatures & VK_FORMAT_FEATURE_UNIFORM_TEXEL_BUFFER_BIT))
      throw std::runtime_error(std::string(ctx.properties().deviceName) + " cannot read 3 x 32-bit texel buffers (format " +
                               std::to_string(format) + "), which the renderer needs");
  }
  if (elements > ctx.properties().limits.maxTexelBufferElements)
    throw std::runtime_error("the mesh needs texel buffers of " + std::to_string(elements) + " elements, more than " +
                             std::string(ctx.properties().deviceName) + "'s texel buffer limit of " +
                             std::to_string(ctx.properties().limits.maxTexelBufferElements));
}

// Trilinear, repeating (texture coordinates outside 0..1 tile the image, as OBJ's do).
vk::Sampler make_sampler(VkDevice device) {
  VkSamplerCreateInfo info{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  info.magFilter = info.minFilter = VK_FILTER_LINEAR;
  info.mipmapMode = VK_SAMPLER_MIPMAP_MODE_LINEAR;
  info.addressModeU = info.addressModeV = info.addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT;
  info.maxLod = VK_LOD_CLAMP_NONE;
  VkSampler sampler;
  VK_CHECK(vkCreateSampler(device, &info, nullptr, &sampler));
  return {device, sampler};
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
constexpr vk::Scope compute_read_write{VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                                       VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT};

uint32_t groups(int count, uint32_t size) { return (static_cast<uint32_t>(count) + size - 1) / size; }

gpu::PickConstants pick_constants(const RenderFrame& frame, const Ray& ray, int triangle_count) {
  gpu::PickConstants pc{};
  pc.origin = glm::vec4(glm::vec3(frame.to_frame(ray.origin)), 1.0f);  // the direction is unit in both frames
  pc.direction = glm::vec4(glm::vec3(ray.direction), 0.0f);
  pc.triangle_count = static_cast<uint32_t>(triangle_count);
  return pc;
}

}  // namespace

const char* to_string(Raster r) { return r == Raster::compute ? "compute" : "hardware"; }

bool is_raster_name(const std::string& name) { return name == "compute" || name == "hardware" || name == "auto"; }

Raster choose_raster(const std::string& name, const vk::Context& ctx) {
  if (!is_raster_name(name)) throw std::invalid_argument("raster '" + name + "' is not one of compute, hardware, auto");
  if (name == "compute") return Raster::compute;
  if (name == "hardware") return Raster::hardware;
  return ctx.properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU ? Raster::compute : Raster::hardware;  // auto
}

MeshRenderer::MeshRenderer(const vk::Context& ctx, VkRenderPass render_pass, const arap::Mesh& mesh)
    : ctx_(ctx),
      frame_(RenderFrame::of(mesh.positions)),
      vertex_count_(mesh.vertex_count()),
      triangle_count_(mesh.triangle_count()) {
  VkDevice device = ctx.device();
  const auto n = static_cast<std::size_t>(vertex_count_), m = static_cast<std::size_t>(triangle_count_);
  // Static data: triangles, and each vertex's fans of neighbours (normal_fans.h) for the normals.
  const NormalFans fans = normal_fans(mesh);
  require_texel_formats(ctx, std::max({fans.entries.size(), n + 1, m}));
  std::vector<uint32_t> tris(3 * m);
  for (std::size_t f = 0; f < m; ++f)
    for (int k = 0; k < 3; ++k)
      tris[3 * f + static_cast<std::size_t>(k)] = static_cast<uint32_t>(mesh.triangles(static_cast<Eigen::Index>(f), k));
  constexpr VkBufferUsageFlags read = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
  constexpr VkBufferUsageFlags read_write = read | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT;
  triangles_ = vk::upload_buffer(ctx, tris.data(), tris.size() * 4, VK_BUFFER_USAGE_INDEX_BUFFER_BIT | read);
  offsets_ = vk::upload_buffer(ctx, fans.offsets.data(), fans.offsets.size() * 4, read);
  fans_ = vk::upload_buffer(ctx, fans.entries.data(), fans.entries.size() * 4, read);

  normals_layout_ = vk::make_layout(device, normals_types, VK_SHADER_STAGE_COMPUTE_BIT);
  pick_layout_ = vk::make_layout(device, pick_types, VK_SHADER_STAGE_COMPUTE_BIT);
  resolve_layout_ = vk::make_layout(device, resolve_types, VK_SHADER_STAGE_COMPUTE_BIT);
  project_layout_ = vk::make_layout(device, project_types, VK_SHADER_STAGE_COMPUTE_BIT);
  raster_layout_ = vk::make_layout(device, raster_types, VK_SHADER_STAGE_COMPUTE_BIT);
  shade_layout_ = vk::make_layout(device, shade_types, VK_SHADER_STAGE_COMPUTE_BIT);
  draw_set_layout_ = vk::make_layout(device, draw_types, VK_SHADER_STAGE_FRAGMENT_BIT);
  textured_set_layout_ = vk::make_layout(device, textured_types, VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT);
  pool_ = make_pool(device, {{normals_types, frames_in_flight},
                             {pick_types, frames_in_flight},
                             {resolve_types, frames_in_flight},
                             {project_types, frames_in_flight},
                             {shade_types, frames_in_flight},
                             {textured_types, frames_in_flight},
                             {raster_types, 1},
                             {draw_types, 1}});
  screen_ = vk::Buffer(ctx, n * 16, read_write, false);
  clip_ = vk::Buffer(ctx, n * 16, read_write, false);
  // Large entries (at most two halves per triangle) from the front, thin ones (one) from the back.
  large_ = vk::Buffer(ctx, 2 * m * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, false);
  constexpr VkBufferUsageFlags dispatch_usage =
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  dispatch_ = vk::Buffer(ctx, sizeof(gpu::RasterDispatch), dispatch_usage, false);
  shade_dispatch_ = vk::Buffer(ctx, sizeof(gpu::DispatchArgs), dispatch_usage, false);
  raster_set_ = allocate_set(device, pool_, raster_layout_);
  // Each triangle's colour (none until set_face_colours), read by both rasters' shading.
  face_colours_ = vk::Buffer(ctx, std::max<std::size_t>(m, 1) * 4, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
  std::fill_n(face_colours_.as<uint32_t>(), std::max<std::size_t>(m, 1), 0u);
  face_texels_ = view(views_, face_colours_.handle(), VK_FORMAT_R8G8B8A8_UNORM);
  draw_set_ = allocate_set(device, pool_, draw_set_layout_);
  write_set(device, draw_set_, draw_types, {{DRAW_BINDING_FACE_COLOURS, face_colours_.handle(), face_texels_}});
  sampler_ = make_sampler(device);
  const VkBufferView triangle_texels = view(views_, triangles_.handle(), VK_FORMAT_R32G32B32_UINT),
                     screen_texels = view(views_, screen_.handle(), VK_FORMAT_R32G32B32A32_SFLOAT),
                     clip_texels = view(views_, clip_.handle(), VK_FORMAT_R32G32B32A32_SFLOAT);

  for (Frame& fr : frames_) {
    fr.positions = vk::Buffer(ctx, n * 12, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | read, true);
    fr.flags = vk::Buffer(ctx, n * 4, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | read, true);
    fr.normals = vk::Buffer(ctx, n * 16, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | read_write, false);
    fr.nearest = vk::Buffer(ctx, 8, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
    fr.pick_result = vk::Buffer(ctx, sizeof(gpu::PickResult), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::fill_n(fr.flags.as<uint32_t>(), n, 0u);
    *fr.pick_result.as<gpu::PickResult>() = {};
    fr.positions_texels = view(views_, fr.positions.handle(), VK_FORMAT_R32G32B32_SFLOAT);
    fr.flags_texels = view(views_, fr.flags.handle(), VK_FORMAT_R32_UINT);
    fr.normals_texels = view(views_, fr.normals.handle(), VK_FORMAT_R32G32B32A32_SFLOAT);
    fr.normals_set = allocate_set(device, pool_, normals_layout_);
    fr.pick_set = allocate_set(device, pool_, pick_layout_);
    fr.resolve_set = allocate_set(device, pool_, resolve_layout_);
    fr.project_set = allocate_set(device, pool_, project_layout_);
    fr.shade_set = allocate_set(device, pool_, shade_layout_);
    fr.textured_set = allocate_set(device, pool_, textured_set_layout_);
    write_set(device, fr.project_set, project_types,
              {{PROJECT_BINDING_POSITIONS, fr.positions.handle(), fr.positions_texels},
               {PROJECT_BINDING_SCREEN, screen_.handle(), screen_texels},
               {PROJECT_BINDING_CLIP, clip_.handle(), clip_texels}});
    write_set(device, fr.normals_set, normals_types,
              {{NORMALS_BINDING_POSITIONS, fr.positions.handle(), fr.positions_texels},
               {NORMALS_BINDING_OFFSETS, offsets_.handle(), view(views_, offsets_.handle(), VK_FORMAT_R32_UINT)},
               {NORMALS_BINDING_FANS, fans_.handle(), view(views_, fans_.handle(), VK_FORMAT_R32_UINT)},
               {NORMALS_BINDING_NORMALS, fr.normals.handle(), fr.normals_texels}});
    write_set(device, fr.pick_set, pick_types,
              {{PICK_BINDING_POSITIONS, fr.positions.handle()},
               {PICK_BINDING_TRIANGLES, triangles_.handle()},
               {PICK_BINDING_NEAREST, fr.nearest.handle()}});
    write_set(device, fr.resolve_set, resolve_types,
              {{RESOLVE_BINDING_POSITIONS, fr.positions.handle()},
               {RESOLVE_BINDING_TRIANGLES, triangles_.handle()},
               {RESOLVE_BINDING_NEAREST, fr.nearest.handle()},
               {RESOLVE_BINDING_RESULT, fr.pick_result.handle()}});
    set_positions(static_cast<int>(&fr - frames_.data()), mesh.positions);
  }
  triangle_texels_ = triangle_texels;
  screen_texels_ = screen_texels;
  clip_texels_ = clip_texels;

  normals_pipeline_layout_ =
      vk::make_pipeline_layout(device, normals_layout_, sizeof(gpu::NormalsConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  pick_pipeline_layout_ = vk::make_pipeline_layout(device, pick_layout_, sizeof(gpu::PickConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  resolve_pipeline_layout_ =
      vk::make_pipeline_layout(device, resolve_layout_, sizeof(gpu::PickConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  normals_pipeline_ = vk::make_compute_pipeline(device, normals_pipeline_layout_, normals_comp_spv, sizeof normals_comp_spv);
  pick_pipeline_ = vk::make_compute_pipeline(device, pick_pipeline_layout_, pick_comp_spv, sizeof pick_comp_spv);
  resolve_pipeline_ =
      vk::make_compute_pipeline(device, resolve_pipeline_layout_, pick_resolve_comp_spv, sizeof pick_resolve_comp_spv);

  draw_layout_ = vk::make_pipeline_layout(device, draw_set_layout_, sizeof(gpu::DrawConstants),
                                          VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT);
  textured_layout_ = vk::make_pipeline_layout(device, textured_set_layout_, sizeof(gpu::DrawConstants),
                                              VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT);
  render_pass_ = render_pass;
  fill_pipeline_ = make_draw_pipeline(false, false);
  wire_pipeline_ = make_draw_pipeline(true, false);

  project_pipeline_layout_ =
      vk::make_pipeline_layout(device, project_layout_, sizeof(gpu::RasterConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  raster_pipeline_layout_ =
      vk::make_pipeline_layout(device, raster_layout_, sizeof(gpu::RasterConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  shade_pipeline_layout_ =
      vk::make_pipeline_layout(device, shade_layout_, sizeof(gpu::ShadeConstants), VK_SHADER_STAGE_COMPUTE_BIT);
  project_pipeline_ = vk::make_compute_pipeline(device, project_pipeline_layout_, project_comp_spv, sizeof project_comp_spv);
  raster_pipeline_ = vk::make_compute_pipeline(device, raster_pipeline_layout_, raster_comp_spv, sizeof raster_comp_spv);
  large_pipeline_ =
      vk::make_compute_pipeline(device, raster_pipeline_layout_, raster_large_comp_spv, sizeof raster_large_comp_spv);
  thin_pipeline_ = vk::make_compute_pipeline(device, raster_pipeline_layout_, raster_thin_comp_spv, sizeof raster_thin_comp_spv);
  tiles_pipeline_ = vk::make_compute_pipeline(device, raster_pipeline_layout_, tiles_comp_spv, sizeof tiles_comp_spv);
  set_texture(nullptr, {});  // none yet: a white texel and no coordinates, so that every set is whole
  queries_ = vk::make_timestamp_pool(device, QUERIES_PER_FRAME * frames_in_flight);
}

void MeshRenderer::resize_visibility(VkExtent2D extent) {
  if (extent.width == visibility_extent_.width && extent.height == visibility_extent_.height && visibility_) return;
  const VkDeviceSize pixels = VkDeviceSize{extent.width} * extent.height;
  if (pixels > ctx_.properties().limits.maxTexelBufferElements)
    throw std::runtime_error("a " + std::to_string(extent.width) + "x" + std::to_string(extent.height) +
                             " image has more pixels than the compute raster's limit on " + ctx_.properties().deviceName +
                             " (" + std::to_string(ctx_.properties().limits.maxTexelBufferElements) + "): use --raster hardware");
  // Rare (a resize): the old buffers, their views and the sets that name them may be in use by a frame in flight.
  vkDeviceWaitIdle(ctx_.device());
  extent_views_.clear();
  constexpr VkBufferUsageFlags texel_usage = VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT;
  visibility_ = vk::Buffer(
      ctx_, pixels * 8,
      VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT |
          VK_BUFFER_USAGE_TRANSFER_SRC_BIT,
      false);
  colour_ = vk::Buffer(ctx_, pixels * 4, texel_usage | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  const VkDeviceSize tiles =
      VkDeviceSize{(extent.width + SHADE_TILE - 1) / SHADE_TILE} * ((extent.height + SHADE_TILE - 1) / SHADE_TILE);
  tile_list_ = vk::Buffer(ctx_, tiles * 4, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, false);
  visibility_extent_ = extent;
  const VkBufferView visibility_words = view(extent_views_, visibility_.handle(), VK_FORMAT_R32G32_UINT),
                     tile_texels = view(extent_views_, tile_list_.handle(), VK_FORMAT_R32_UINT),
                     colour_texels = view(extent_views_, colour_.handle(), VK_FORMAT_R32_UINT);
  write_set(ctx_.device(), raster_set_, raster_types,
            {{RASTER_BINDING_SCREEN, screen_.handle(), screen_texels_},
             {RASTER_BINDING_CLIP, clip_.handle(), clip_texels_},
             {RASTER_BINDING_TRIANGLES, triangles_.handle(), triangle_texels_},
             {RASTER_BINDING_VISIBILITY, visibility_.handle()},
             {RASTER_BINDING_LARGE, large_.handle()},
             {RASTER_BINDING_DISPATCH, dispatch_.handle()},
             {RASTER_BINDING_TILE_LIST, tile_list_.handle()},
             {RASTER_BINDING_SHADE_DISPATCH, shade_dispatch_.handle()},
             {RASTER_BINDING_VISIBILITY_READ, visibility_.handle(), visibility_words}});
  for (const Frame& fr : frames_)
    write_set(ctx_.device(), fr.shade_set, shade_types,
              {{SHADE_BINDING_VISIBILITY, visibility_.handle(), visibility_words},
               {SHADE_BINDING_TRIANGLES, triangles_.handle(), triangle_texels_},
               {SHADE_BINDING_POSITIONS, fr.positions.handle(), fr.positions_texels},
               {SHADE_BINDING_NORMALS, fr.normals.handle(), fr.normals_texels},
               {SHADE_BINDING_FLAGS, fr.flags.handle(), fr.flags_texels},
               {SHADE_BINDING_COLOUR, colour_.handle(), colour_texels},
               {SHADE_BINDING_TILE_LIST, tile_list_.handle(), tile_texels},
               {SHADE_BINDING_DISPATCH, shade_dispatch_.handle()},
               {SHADE_BINDING_FACE_COLOURS, face_colours_.handle(), face_texels_},
               {SHADE_BINDING_UVS, uvs_.handle(), uv_texels_},
               {SHADE_BINDING_TEXTURE, VK_NULL_HANDLE, VK_NULL_HANDLE, texture_.view(), sampler_}});
}

void MeshRenderer::write_texture_sets() {
  for (const Frame& fr : frames_) {
    if (visibility_)  // else resize_visibility writes them whole
      write_set(ctx_.device(), fr.shade_set, shade_types,
                {{SHADE_BINDING_UVS, uvs_.handle(), uv_texels_},
                 {SHADE_BINDING_TEXTURE, VK_NULL_HANDLE, VK_NULL_HANDLE, texture_.view(), sampler_}});
    write_set(ctx_.device(), fr.textured_set, textured_types,
              {{TEXTURED_BINDING_TRIANGLES, triangles_.handle(), triangle_texels_},
               {TEXTURED_BINDING_POSITIONS, fr.positions.handle(), fr.positions_texels},
               {TEXTURED_BINDING_NORMALS, fr.normals.handle(), fr.normals_texels},
               {TEXTURED_BINDING_FLAGS, fr.flags.handle(), fr.flags_texels},
               {TEXTURED_BINDING_FACE_COLOURS, face_colours_.handle(), face_texels_},
               {TEXTURED_BINDING_UVS, uvs_.handle(), uv_texels_},
               {TEXTURED_BINDING_TEXTURE, VK_NULL_HANDLE, VK_NULL_HANDLE, texture_.view(), sampler_}});
  }
}

void MeshRenderer::make_shade_pipelines() {
  // Those a draw can ask for now, each made once (each costs a compile on lavapipe).
  for (uint32_t wire = 0; wire < 2; ++wire)
    for (const uint32_t faces : {0u, has_face_colours_ ? 1u : 0u})
      for (const uint32_t texture : {0u, has_texture_ ? 1u : 0u})
        if (vk::Pipeline& p = shade_pipelines_[wire + 2 * faces + 4 * texture]; !p)
          p = vk::make_compute_pipeline(ctx_.device(), shade_pipeline_layout_, shade_comp_spv, sizeof shade_comp_spv,
                                        {wire, faces, texture});
}

vk::Pipeline MeshRenderer::make_draw_pipeline(bool wire, bool faces) const {
  VkDevice device = ctx_.device();
  const vk::ShaderModule vert = vk::make_shader(device, mesh_vert_spv, sizeof mesh_vert_spv);
  const vk::ShaderModule frag = faces ? vk::make_shader(device, mesh_faces_frag_spv, sizeof mesh_faces_frag_spv)
                                      : vk::make_shader(device, mesh_frag_spv, sizeof mesh_frag_spv);
  vk::GraphicsPipelineDesc desc;
  desc.render_pass = render_pass_;
  desc.layout = draw_layout_;
  desc.vertex = vert;
  desc.fragment = frag;
  desc.bindings.resize(3);
  desc.bindings[MESH_INPUT_POSITION] = {12, VK_FORMAT_R32G32B32_SFLOAT};
  desc.bindings[MESH_INPUT_NORMAL] = {16, VK_FORMAT_R32G32B32A32_SFLOAT};
  desc.bindings[MESH_INPUT_FLAGS] = {4, VK_FORMAT_R32_UINT};
  desc.depth_bias = !wire;  // pushes the filled triangles back, so that the lines drawn over them win
  if (wire) desc.polygon_mode = VK_POLYGON_MODE_LINE, desc.depth_compare = VK_COMPARE_OP_LESS_OR_EQUAL;
  return vk::make_graphics_pipeline(device, desc);
}

VkBufferView MeshRenderer::view(std::vector<vk::BufferView>& owner, VkBuffer buffer, VkFormat format) const {
  owner.push_back(vk::make_buffer_view(ctx_.device(), buffer, format));
  return owner.back();
}

MeshRenderer::~MeshRenderer() { vkDeviceWaitIdle(ctx_.device()); }  // the owners release the rest

void MeshRenderer::set_positions(int f, const arap::Positions& p) const { frame_.write(p, positions(f)); }

bool MeshRenderer::set_face_colours(const arap::Colours& colours) {
  if (colours.rows() != 0 && colours.rows() != triangle_count_) return false;
  vkDeviceWaitIdle(ctx_.device());  // rare (a mesh opened): a frame in flight may be reading them
  auto* packed = face_colours_.as<uint32_t>();
  for (Eigen::Index f = 0; f < colours.rows(); ++f)
    packed[f] = glm::packUnorm4x8(glm::vec4(colours(f, 0), colours(f, 1), colours(f, 2), 1.0f));
  has_face_colours_ = colours.rows() > 0;
  // The passes that read them, made the first time a mesh has some. The hardware raster's needs
  // gl_PrimitiveID, which made llvmpipe's draw about 1.5 times slower: a mesh without face colours never uses
  // it (docs/PERFORMANCE.md, session 34).
  make_shade_pipelines();
  if (has_face_colours_ && ctx_.fragment_primitive_id() && !fill_faces_pipeline_) fill_faces_pipeline_ = make_draw_pipeline(false, true);
  return true;
}

bool MeshRenderer::set_texture(const arap::TextureImage* image, const arap::CornerUvs& uvs) {
  const bool textured = image != nullptr && image->width > 0 && image->height > 0;
  if (textured && (uvs.rows() != triangle_count_ || image->rgba.size() != 4 * std::size_t(image->width) * std::size_t(image->height)))
    return false;
  const VkPhysicalDeviceLimits& limits = ctx_.properties().limits;
  if (textured && (static_cast<uint32_t>(image->width) > limits.maxImageDimension2D ||
                   static_cast<uint32_t>(image->height) > limits.maxImageDimension2D ||
                   3 * static_cast<std::size_t>(triangle_count_) > limits.maxTexelBufferElements))  // a texel a corner
    return false;
  vkDeviceWaitIdle(ctx_.device());  // rare (a mesh opened): a frame in flight may be reading them
  const std::uint8_t white[4] = {255, 255, 255, 255};
  texture_ = textured ? vk::upload_texture(ctx_, image->width, image->height, image->rgba.data())
                      : vk::upload_texture(ctx_, 1, 1, white);
  const std::size_t corners = textured ? 3 * static_cast<std::size_t>(triangle_count_) : 1;
  uv_texels_.reset();
  uvs_ = vk::Buffer(ctx_, corners * 8, VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT, true);
  if (textured)
    std::copy_n(uvs.data(), 6 * static_cast<std::size_t>(triangle_count_), uvs_.as<float>());
  else
    std::fill_n(uvs_.as<float>(), 2, std::nanf(""));
  uv_texels_ = vk::make_buffer_view(ctx_.device(), uvs_.handle(), VK_FORMAT_R32G32_SFLOAT);
  has_texture_ = textured;
  write_texture_sets();
  make_shade_pipelines();
  if (has_texture_ && !textured_pipeline_) {
    VkDevice device = ctx_.device();
    const vk::ShaderModule vert = vk::make_shader(device, mesh_textured_vert_spv, sizeof mesh_textured_vert_spv);
    const vk::ShaderModule frag = vk::make_shader(device, mesh_textured_frag_spv, sizeof mesh_textured_frag_spv);
    vk::GraphicsPipelineDesc desc;
    desc.render_pass = render_pass_;
    desc.layout = textured_layout_;
    desc.vertex = vert;
    desc.fragment = frag;
    desc.depth_bias = true;  // as the filled draw: the wireframe's lines win over it
    textured_pipeline_ = vk::make_graphics_pipeline(device, desc);
  }
  return true;
}

PickResult MeshRenderer::pick_result(int f) const {
  const gpu::PickResult& r = *frames_[static_cast<std::size_t>(f)].pick_result.as<gpu::PickResult>();
  PickResult p;
  if (!r.hit) return p;
  p.hit = true;
  p.triangle = static_cast<int>(r.triangle);
  p.vertex = static_cast<int>(r.vertex);
  p.barycentric = glm::dvec3(glm::vec3(r.barycentric));
  p.position = frame_.to_world(glm::dvec3(glm::vec3(r.position)));
  p.depth = r.position.w / frame_.scale;
  return p;
}

void MeshRenderer::record_compute(VkCommandBuffer cmd, int f, const DrawSettings& settings) {
  const bool compute = settings.raster == Raster::compute && settings.extent.width > 0 && settings.extent.height > 0;
  if (compute) resize_visibility(settings.extent);
  Frame& fr = frames_[static_cast<std::size_t>(f)];
  const uint32_t q = static_cast<uint32_t>(QUERIES_PER_FRAME * f);
  const bool normals = settings.positions_changed || !fr.normals_valid;
  fr.normals_valid = true;
  fr.computed = compute;
  vkCmdResetQueryPool(cmd, queries_, q, QUERIES_PER_FRAME);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, q + QUERY_NORMALS_BEGIN);
  // The previous frame's reads of the shared buffers (the raster's, below) end before this frame
  // writes them.
  vk::memory_barrier(cmd,
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT,
                      VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT},
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                      VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT});
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, normals_pipeline_layout_, 0, 1, &fr.normals_set, 0, nullptr);
  const gpu::NormalsConstants pc{static_cast<uint32_t>(vertex_count_), 0, 0, 0};
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, normals_pipeline_);
  vkCmdPushConstants(cmd, normals_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  if (normals) vkCmdDispatch(cmd, groups(vertex_count_, NORMALS_GROUP), 1, 1);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_NORMALS_END);
  vk::buffer_barrier(
      cmd, fr.normals.handle(), compute_write,
      {VK_PIPELINE_STAGE_VERTEX_INPUT_BIT | VK_PIPELINE_STAGE_VERTEX_SHADER_BIT | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT |
           VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
       VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT | VK_ACCESS_SHADER_READ_BIT});
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, q + QUERY_RASTER_BEGIN);
  if (compute) {
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, project_pipeline_layout_, 0, 1, &fr.project_set, 0, nullptr);
    record_raster(cmd, settings);
  }
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_RASTER_END);
  // Until a pick is recorded, its two timestamps mark the same instant. (The overlay's are written by
  // record_overlay_*, inside the render pass, where a query cannot be reset again.)
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_PICK_BEGIN);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_PICK_END);
}

void MeshRenderer::record_raster(VkCommandBuffer cmd, const DrawSettings& settings) const {
  gpu::RasterConstants pc{};
  pc.view_projection = glm::mat4(settings.view_projection * frame_.frame_to_world());
  pc.count = static_cast<uint32_t>(vertex_count_);
  pc.width = visibility_extent_.width;
  pc.height = visibility_extent_.height;
  pc.large_threshold = large_threshold_;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, project_pipeline_);
  vkCmdPushConstants(cmd, project_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, groups(vertex_count_, PROJECT_GROUP), 1, 1);
  vkCmdFillBuffer(cmd, visibility_.handle(), 0, VK_WHOLE_SIZE, VISIBILITY_EMPTY);
  const gpu::RasterDispatch none_listed{{0, 1, 1, 0}, {0, 1, 1, 0}};
  const gpu::DispatchArgs none_shaded{0, 1, 1, 0};
  vkCmdUpdateBuffer(cmd, dispatch_.handle(), 0, sizeof none_listed, &none_listed);
  vkCmdUpdateBuffer(cmd, shade_dispatch_.handle(), 0, sizeof none_shaded, &none_shaded);
  vk::memory_barrier(cmd,
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                      VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT},
                     compute_read_write);
  pc.count = static_cast<uint32_t>(triangle_count_);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, raster_pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, raster_pipeline_layout_, 0, 1, &raster_set_, 0, nullptr);
  vkCmdPushConstants(cmd, raster_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, groups(triangle_count_, RASTER_GROUP), 1, 1);
  vk::memory_barrier(cmd, compute_write,
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT,
                      VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT});
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, large_pipeline_);
  vkCmdDispatchIndirect(cmd, dispatch_.handle(), offsetof(gpu::RasterDispatch, large));
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, thin_pipeline_);  // no barrier: both only atomicMin
  vkCmdDispatchIndirect(cmd, dispatch_.handle(), offsetof(gpu::RasterDispatch, thin));
  vk::memory_barrier(cmd, compute_write, compute_read_write);
  const uint32_t tiles_x = (pc.width + SHADE_TILE - 1) / SHADE_TILE, tiles_y = (pc.height + SHADE_TILE - 1) / SHADE_TILE;
  pc.count = tiles_x * tiles_y;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, tiles_pipeline_);
  vkCmdPushConstants(cmd, raster_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, (pc.count + TILES_GROUP - 1) / TILES_GROUP, 1, 1);
  vk::memory_barrier(cmd, compute_write,
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT,
                      VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT});
}

void MeshRenderer::record_pick_visible(VkCommandBuffer cmd, int f, int x, int y, const Ray& ray) const {
  const Frame& fr = frames_[static_cast<std::size_t>(f)];
  vkCmdFillBuffer(cmd, fr.nearest.handle(), 0, 8, VISIBILITY_EMPTY);
  if (visibility_ && x >= 0 && y >= 0 && static_cast<uint32_t>(x) < visibility_extent_.width &&
      static_cast<uint32_t>(y) < visibility_extent_.height) {
    vk::buffer_barrier(cmd, fr.nearest.handle(), {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                       {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT});
    const VkBufferCopy region{(VkDeviceSize{static_cast<uint32_t>(y)} * visibility_extent_.width + static_cast<uint32_t>(x)) * 8,
                              0, 8};
    vkCmdCopyBuffer(cmd, visibility_.handle(), fr.nearest.handle(), 1, &region);
  }
  vk::buffer_barrier(cmd, fr.nearest.handle(), {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT});
  record_resolve(cmd, fr, ray);
}

void MeshRenderer::record_resolve(VkCommandBuffer cmd, const Frame& fr, const Ray& ray) const {
  const gpu::PickConstants pc = pick_constants(frame_, ray, triangle_count_);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, resolve_pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, resolve_pipeline_layout_, 0, 1, &fr.resolve_set, 0, nullptr);
  vkCmdPushConstants(cmd, resolve_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, 1, 1, 1);
  vk::buffer_barrier(cmd, fr.pick_result.handle(), compute_write, {VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT});
}

void MeshRenderer::record_pick(VkCommandBuffer cmd, int f, const Ray& ray, bool timed) const {
  const Frame& fr = frames_[static_cast<std::size_t>(f)];
  const uint32_t q = static_cast<uint32_t>(QUERIES_PER_FRAME * f);
  if (timed) {
    vkCmdResetQueryPool(cmd, queries_, q + QUERY_PICK_BEGIN, 2);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, q + QUERY_PICK_BEGIN);
  }
  vkCmdFillBuffer(cmd, fr.nearest.handle(), 0, 8, VISIBILITY_EMPTY);
  vk::buffer_barrier(cmd, fr.nearest.handle(), {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT});
  const gpu::PickConstants pc = pick_constants(frame_, ray, triangle_count_);
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pick_pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pick_pipeline_layout_, 0, 1, &fr.pick_set, 0, nullptr);
  vkCmdPushConstants(cmd, pick_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatch(cmd, (static_cast<uint32_t>(triangle_count_) + PICK_GROUP - 1) / PICK_GROUP, 1, 1);
  vk::buffer_barrier(cmd, fr.nearest.handle(), compute_write, {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT});
  record_resolve(cmd, fr, ray);
  if (timed) vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, q + QUERY_PICK_END);
}

void MeshRenderer::record_fill(VkCommandBuffer cmd, int f, const DrawSettings& s, const FrameImage& image) const {
  const Frame& fr = frames_[static_cast<std::size_t>(f)];
  const uint32_t q = static_cast<uint32_t>(QUERIES_PER_FRAME * f);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, q + QUERY_MESH_BEGIN);
  const VkExtent2D e = visibility_extent_;
  if (!visibility_ || image.extent.width != e.width || image.extent.height != e.height) {
    // No visibility buffer of this size (record_compute was not given the target's extent): background.
    const VkClearColorValue clear{{image.background[0], image.background[1], image.background[2], 1.0f}};
    const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vkCmdClearColorImage(cmd, image.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &clear, 1, &range);
    vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, queries_, q + QUERY_MESH_END);
    return;
  }
  // The pixel (x, y)'s ray: eye + t (d0 + x dx + y dy), from three points of the far plane (affine in
  // the pixel for a perspective camera), unprojected in double precision.
  const glm::dmat4 inverse = glm::inverse(s.view_projection * frame_.frame_to_world());
  const glm::dvec3 eye = frame_.to_frame(s.eye);
  const auto far_point = [&](double x, double y) {
    const glm::dvec4 h = inverse * glm::dvec4(2.0 * x / e.width - 1.0, 2.0 * y / e.height - 1.0, 1.0, 1.0);
    return glm::dvec3(h) / h.w;
  };
  const glm::dvec3 p00 = far_point(0, 0), p10 = far_point(1, 0), p01 = far_point(0, 1);
  gpu::ShadeConstants pc{};
  pc.eye = glm::vec4(glm::vec3(eye), 1.0f);
  pc.key_light = glm::vec4(glm::vec3(s.key_light), 0.0f);
  pc.d0 = glm::vec4(glm::vec3(p00 - eye), 0.0f);
  pc.dx = glm::vec4(glm::vec3(p10 - p00), 0.0f);
  pc.dy = glm::vec4(glm::vec3(p01 - p00), 0.0f);
  pc.base_colour = glm::vec4(s.colour, 1.0f);
  pc.wire_colour = glm::vec4(s.wire_colour, 1.0f);
  pc.width = e.width;
  pc.height = e.height;
  pc.bgra = image.format == VK_FORMAT_B8G8R8A8_UNORM ? 1u : 0u;
  // The background everywhere first: shade.comp visits only the tiles a triangle touched.
  const glm::vec3 bg(image.background[0], image.background[1], image.background[2]);
  vkCmdFillBuffer(cmd, colour_.handle(), 0, VK_WHOLE_SIZE,
                  glm::packUnorm4x8(glm::vec4(pc.bgra ? glm::vec3(bg.b, bg.g, bg.r) : bg, 1.0f)));
  vk::buffer_barrier(cmd, colour_.handle(), {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                     {VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT});
  const bool faces = s.face_colours && has_face_colours_, texture = s.texture && has_texture_;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE,
                    shade_pipelines_[(s.wireframe ? 1 : 0) + (faces ? 2 : 0) + (texture ? 4 : 0)]);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, shade_pipeline_layout_, 0, 1, &fr.shade_set, 0, nullptr);
  vkCmdPushConstants(cmd, shade_pipeline_layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
  vkCmdDispatchIndirect(cmd, shade_dispatch_.handle(), 0);
  vk::buffer_barrier(cmd, colour_.handle(), compute_write, {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT});
  VkBufferImageCopy region{};
  region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
  region.imageExtent = {e.width, e.height, 1};
  vkCmdCopyBufferToImage(cmd, colour_.handle(), image.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, queries_, q + QUERY_MESH_END);
}

void MeshRenderer::record_draw(VkCommandBuffer cmd, int f, const DrawSettings& s) const {
  if (s.raster == Raster::compute) return;  // drawn by record_fill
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
  pc.view_projection = glm::mat4(s.view_projection * frame_.frame_to_world());
  pc.eye = glm::vec4(glm::vec3(frame_.to_frame(s.eye)), 1.0f);
  pc.key_light = glm::vec4(glm::vec3(s.key_light), 0.0f);
  pc.base_colour = glm::vec4(s.colour, 1.0f);
  const bool faces = s.face_colours && has_face_colours_ && fill_faces_pipeline_;
  pc.face_colours = faces ? 1u : 0u;
  const VkShaderStageFlags stages = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
  if (s.texture && has_texture_) {
    // Each corner apart, with its own coordinates; the face colours come flat from the vertex shader.
    pc.face_colours = s.face_colours && has_face_colours_ ? 1u : 0u;
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, textured_pipeline_);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, textured_layout_, 0, 1, &fr.textured_set, 0, nullptr);
    vkCmdPushConstants(cmd, textured_layout_, stages, 0, sizeof pc, &pc);
    vkCmdDraw(cmd, static_cast<uint32_t>(3 * triangle_count_), 1, 0, 0);
  } else {
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, faces ? fill_faces_pipeline_ : fill_pipeline_);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, draw_layout_, 0, 1, &draw_set_, 0, nullptr);
    vkCmdPushConstants(cmd, draw_layout_, stages, 0, sizeof pc, &pc);
    vkCmdDrawIndexed(cmd, static_cast<uint32_t>(3 * triangle_count_), 1, 0, 0, 0);
  }
  if (s.wireframe) {
    pc.base_colour = glm::vec4(s.wire_colour, 0.0f);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, wire_pipeline_);
    vkCmdPushConstants(cmd, draw_layout_, stages, 0, sizeof pc, &pc);
    vkCmdDrawIndexed(cmd, static_cast<uint32_t>(3 * triangle_count_), 1, 0, 0, 0);
  }
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, q + QUERY_MESH_END);
}

std::vector<uint64_t> MeshRenderer::download_visibility() const {
  if (!visibility_) return {};
  vk::Buffer staging(ctx_, visibility_.size(), VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  ctx_.immediate_submit([&](VkCommandBuffer cmd) {
    const VkBufferCopy region{0, 0, visibility_.size()};
    vkCmdCopyBuffer(cmd, visibility_.handle(), staging.handle(), 1, &region);
    vk::buffer_barrier(cmd, staging.handle(), {VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT},
                       {VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT});
  });
  const auto* data = staging.as<uint64_t>();
  return std::vector<uint64_t>(data, data + visibility_.size() / 8);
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

FrameRecorder mesh_frame(MeshRenderer& renderer, const DrawSettings& settings) {
  FrameRecorder r;
  r.before_pass = [&renderer, &settings](VkCommandBuffer c, int f) { renderer.record_compute(c, f, settings); };
  if (settings.raster == Raster::compute)
    r.fill = [&renderer, &settings](VkCommandBuffer c, int f, const FrameImage& image) {
      renderer.record_fill(c, f, settings, image);
    };
  else r.in_pass = [&renderer, &settings](VkCommandBuffer c, int f) { renderer.record_draw(c, f, settings); };
  return r;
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
  PassTimes times{span(QUERY_NORMALS_BEGIN, QUERY_NORMALS_END), span(QUERY_RASTER_BEGIN, QUERY_RASTER_END),
                  span(QUERY_MESH_BEGIN, QUERY_MESH_END), span(QUERY_PICK_BEGIN, QUERY_PICK_END), 0.0};
  times.begin_ticks = {t[QUERY_NORMALS_BEGIN], t[QUERY_RASTER_BEGIN], t[QUERY_MESH_BEGIN], t[QUERY_PICK_BEGIN], 0};
  if (!frames_[static_cast<std::size_t>(f)].computed) times.raster_ms = 0, times.begin_ticks[1] = 0;  // its timestamps bracket nothing
  // The overlay pair exists only in frames that drew one.
  if (vkGetQueryPoolResults(ctx_.device(), queries_, first + QUERY_OVERLAY_BEGIN, 2, 2 * sizeof(uint64_t),
                            t + QUERY_OVERLAY_BEGIN, sizeof(uint64_t), VK_QUERY_RESULT_64_BIT) == VK_SUCCESS)
    times.overlay_ms = span(QUERY_OVERLAY_BEGIN, QUERY_OVERLAY_END), times.begin_ticks[4] = t[QUERY_OVERLAY_BEGIN];
  return times;
}

}  // namespace engine

#pragma once
// Draws a deforming triangle mesh: positions come from a host-visible mapped buffer per frame in flight
// (the solver worker's results are copied in there), a compute pass recomputes vertex normals from them
// every frame, the mesh is shaded two-sided with per-vertex state colours and an optional wireframe, and
// a compute ray-pick finds the nearest triangle under a ray on the GPU, from the current positions.
#include <array>
#include <cstdint>
#include <vector>

#include "arap/mesh.h"
#include "engine/render/camera.h"
#include "engine/vk/owned.h"
#include "engine/vk/resources.h"
#include "shared.h"

namespace engine {

inline constexpr int frames_in_flight = 2;

struct DrawSettings {
  glm::mat4 view_projection{1.0f};
  glm::vec3 eye{0, 0, 1};
  glm::vec3 colour{0.78f, 0.80f, 0.84f};
  bool wireframe = false;
  glm::vec3 wire_colour{0.1f, 0.1f, 0.12f};
};

// GPU time of each pass of the last completed frame, in milliseconds.
struct PassTimes {
  double normals_ms = 0, mesh_ms = 0, pick_ms = 0, overlay_ms = 0;
};

class MeshRenderer {
 public:
  MeshRenderer(const vk::Context& ctx, VkRenderPass render_pass, const arap::Mesh& mesh);
  ~MeshRenderer();
  MeshRenderer(const MeshRenderer&) = delete;
  MeshRenderer& operator=(const MeshRenderer&) = delete;

  int vertex_count() const { return vertex_count_; }
  int triangle_count() const { return triangle_count_; }

  // The mapped buffers of frame `f`: 3 floats per vertex, one flags word per vertex (VERTEX_* bits).
  float* positions(int f) const { return frames_[static_cast<std::size_t>(f)].positions.as<float>(); }
  uint32_t* flags(int f) const { return frames_[static_cast<std::size_t>(f)].flags.as<uint32_t>(); }
  void set_positions(int f, const arap::Positions& p) const;
  const vk::Buffer& normals(int f) const { return frames_[static_cast<std::size_t>(f)].normals; }

  // Outside a render pass: normals from frame f's positions, then (optionally) the pick of `ray`.
  void record_compute(VkCommandBuffer cmd, int f) const;
  // `timed`: bracket with frame f's pick timestamps (off for picks submitted between frames).
  void record_pick(VkCommandBuffer cmd, int f, const Ray& ray, bool timed = true) const;
  // Inside the render pass.
  void record_draw(VkCommandBuffer cmd, int f, const DrawSettings& settings) const;
  // After frame f's commands completed.
  gpu::PickResult pick_result(int f) const { return *frames_[static_cast<std::size_t>(f)].pick_result.as<gpu::PickResult>(); }
  PassTimes pass_times(int f) const;
  // Bracket what the caller draws over the mesh (the ImGui panel), inside the render pass.
  void record_overlay_begin(VkCommandBuffer cmd, int f) const;
  void record_overlay_end(VkCommandBuffer cmd, int f) const;
  // Copies frame f's normals back to the host (tests and tools; waits for the device).
  std::vector<glm::vec4> download_normals(int f) const;

 private:
  struct Frame {
    vk::Buffer positions, flags, normals, nearest, pick_result;
    VkDescriptorSet normals_set = VK_NULL_HANDLE, pick_set = VK_NULL_HANDLE, resolve_set = VK_NULL_HANDLE;
  };
  const vk::Context& ctx_;
  int vertex_count_, triangle_count_;
  vk::Buffer triangles_, offsets_, incident_;
  std::array<Frame, frames_in_flight> frames_;
  // Declared in creation order: members are destroyed in reverse, pipelines before their layouts.
  vk::DescriptorPool pool_;
  vk::DescriptorSetLayout normals_layout_, pick_layout_, resolve_layout_;
  vk::PipelineLayout normals_pipeline_layout_, pick_pipeline_layout_, resolve_pipeline_layout_, draw_layout_;
  vk::Pipeline normals_pipeline_, pick_pipeline_, resolve_pipeline_, fill_pipeline_, wire_pipeline_;
  vk::QueryPool queries_;  // QUERIES_PER_FRAME timestamps per frame (shared.h)
};

}  // namespace engine

#pragma once
// Draws a deforming triangle mesh: positions come from a host-visible mapped buffer per frame in flight
// (the solver worker's results are copied in there), a compute pass recomputes vertex normals from them
// every frame, the mesh is shaded two-sided with per-vertex state colours and an optional wireframe, and
// a compute ray-pick finds the nearest triangle under a ray on the GPU, from the current positions.
//
// Two rasters draw it. `compute`: project.comp, raster.comp, raster_thin.comp and raster_large.comp fill
// a visibility buffer (64 bits per pixel: depth << 32 | triangle) with atomicMin, and shade.comp shades
// the tiles where a triangle won a pixel; the pick can read the triangle under the cursor from it. `hardware`:
// the graphics pipeline, with a line-mode pass for the wireframe. See docs/ARCHITECTURE.md.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "arap/mesh.h"
#include "arap/mesh_io.h"
#include "engine/render/camera.h"
#include "engine/render/render_frame.h"
#include "engine/render/target.h"
#include "engine/vk/owned.h"
#include "engine/vk/resources.h"
#include "shared.h"

namespace engine {

inline constexpr int frames_in_flight = 2;

enum class Raster { compute, hardware };
const char* to_string(Raster r);
// "compute", "hardware" or "auto": compute on a CPU device (lavapipe, where the graphics pipeline's
// single-threaded front end is the bottleneck), hardware on a GPU. Throws std::invalid_argument.
Raster choose_raster(const std::string& name, const vk::Context& ctx);
bool is_raster_name(const std::string& name);

struct DrawSettings {
  Raster raster = Raster::hardware;
  VkExtent2D extent{0, 0};  // of the target: the compute raster's visibility buffer
  // False when this frame slot's positions are those its normals were last computed from: the normals
  // passes are skipped (the editor, while the pose stands still).
  bool positions_changed = true;
  // The camera, in world coordinates (the renderer maps it into its RenderFrame).
  glm::dmat4 view_projection{1.0};
  glm::dvec3 eye{0, 0, 1};
  // The highlight's offset from the eye's direction: up and to the right on the screen, so that the picture
  // turns with the camera (and a Z-up mesh seen with +Z up is lit as a Y-up one).
  glm::dvec3 key_light{0.3, 0.6, 0.0};
  glm::vec3 colour{0.78f, 0.80f, 0.84f};
  bool wireframe = false;
  glm::vec3 wire_colour{0.1f, 0.1f, 0.12f};
  // The surface takes each triangle's colour (MeshRenderer::set_face_colours) instead of `colour`; the
  // vertices' state colours still draw over it. The hardware raster needs fragment_primitive_id().
  bool face_colours = false;
  // The surface takes the texture (MeshRenderer::set_texture) where a triangle has texture coordinates,
  // over the face colours; the state colours still draw over it.
  bool texture = false;

  void look_through(const Camera& camera, double aspect) {
    view_projection = camera.view_projection(aspect);
    eye = camera.eye;
    key_light = 0.3 * camera.right() + 0.6 * camera.screen_up();
  }
};

// A pick's result in world coordinates.
struct PickResult {
  bool hit = false;
  int triangle = -1;
  int vertex = -1;  // the triangle's corner nearest the hit point
  glm::dvec3 barycentric{0.0};  // the weights of the triangle's corners 0, 1, 2
  glm::dvec3 position{0.0};
  double depth = 0;  // the ray parameter t of the hit
};

// GPU time of each pass of the last completed frame, in milliseconds.
// `raster`: the compute raster's passes (0 for hardware); `mesh`: its shade pass, or the hardware draw.
struct PassTimes {
  double normals_ms = 0, raster_ms = 0, mesh_ms = 0, pick_ms = 0, overlay_ms = 0;
  // Each pass's first timestamp in device ticks (normals, raster, mesh, pick, overlay; 0: not recorded).
  std::array<std::uint64_t, 5> begin_ticks{};
};

class MeshRenderer {
 public:
  MeshRenderer(const vk::Context& ctx, VkRenderPass render_pass, const arap::Mesh& mesh);
  ~MeshRenderer();
  MeshRenderer(const MeshRenderer&) = delete;
  MeshRenderer& operator=(const MeshRenderer&) = delete;

  int vertex_count() const { return vertex_count_; }
  int triangle_count() const { return triangle_count_; }

  // Where the GPU's coordinates are (RenderFrame::of the mesh it was made with).
  const RenderFrame& frame() const { return frame_; }
  // The mapped buffers of frame `f`: 3 floats per vertex in frame() coordinates, one flags word per vertex
  // (VERTEX_* bits).
  float* positions(int f) const { return frames_[static_cast<std::size_t>(f)].positions.as<float>(); }
  uint32_t* flags(int f) const { return frames_[static_cast<std::size_t>(f)].flags.as<uint32_t>(); }
  void set_positions(int f, const arap::Positions& p) const;
  // The triangles' colours (a row a triangle, RGB on 0..1), or none (no rows); false, changing nothing, for
  // another count. Waits for the device.
  bool set_face_colours(const arap::Colours& colours);
  bool has_face_colours() const { return has_face_colours_; }
  // The texture and each triangle's corners' coordinates (a row a triangle, NaN for one without), or none
  // (null); false, changing nothing, for another triangle count, or an image (or a coordinate buffer) larger
  // than the device draws.
  // Waits for the device.
  bool set_texture(const arap::TextureImage* image, const arap::CornerUvs& uvs);
  bool has_texture() const { return has_texture_; }
  const vk::Buffer& normals(int f) const { return frames_[static_cast<std::size_t>(f)].normals; }

  // Outside a render pass: normals from frame f's positions and, for the compute raster, the visibility
  // buffer (resized to settings.extent, waiting for the device when that changes).
  void record_compute(VkCommandBuffer cmd, int f, const DrawSettings& settings);
  // The pick of `ray` cast against every triangle. `timed`: bracket with frame f's pick timestamps (off
  // for picks submitted between frames).
  void record_pick(VkCommandBuffer cmd, int f, const Ray& ray, bool timed = true) const;
  // The pick of what is on screen: the triangle the last compute-rastered frame drew at pixel (x, y),
  // met by `ray` (the ray of that frame's camera through the cursor). A miss outside the image.
  void record_pick_visible(VkCommandBuffer cmd, int f, int x, int y, const Ray& ray) const;
  bool has_visibility() const { return static_cast<bool>(visibility_); }
  // The compute raster's shade pass into `image` (FrameRecorder::fill); the hardware raster draws
  // inside the render pass instead (record_draw, which the compute raster leaves empty).
  void record_fill(VkCommandBuffer cmd, int f, const DrawSettings& settings, const FrameImage& image) const;
  void record_draw(VkCommandBuffer cmd, int f, const DrawSettings& settings) const;
  // Triangles whose row-by-row walk would test more than this many pixels take the large-triangle path,
  // and a box above it is never walked whole (tests set 0 to send every triangle there, or a huge value
  // to keep all but the near-clipped in the small and thin paths).
  void set_large_threshold(uint32_t pixels) { large_threshold_ = pixels; }
  // After frame f's commands completed.
  PickResult pick_result(int f) const;
  PassTimes pass_times(int f) const;
  // Bracket what the caller draws over the mesh (the ImGui panel), inside the render pass.
  void record_overlay_begin(VkCommandBuffer cmd, int f) const;
  void record_overlay_end(VkCommandBuffer cmd, int f) const;
  // Copies frame f's normals, or the last visibility buffer (row by row from the top; empty before the
  // first compute-rastered frame), back to the host (tests and tools; waits for the device).
  std::vector<glm::vec4> download_normals(int f) const;
  std::vector<uint64_t> download_visibility() const;

 private:
  struct Frame {
    vk::Buffer positions, flags, normals, nearest, pick_result;
    bool normals_valid = false;
    bool computed = false;  // the last frame recorded here used the compute raster
    VkDescriptorSet normals_set = VK_NULL_HANDLE, pick_set = VK_NULL_HANDLE, resolve_set = VK_NULL_HANDLE,
                    project_set = VK_NULL_HANDLE, shade_set = VK_NULL_HANDLE, textured_set = VK_NULL_HANDLE;
    VkBufferView positions_texels = VK_NULL_HANDLE, flags_texels = VK_NULL_HANDLE, normals_texels = VK_NULL_HANDLE;  // views_ own them
  };
  void resize_visibility(VkExtent2D extent);
  // A view of `buffer` as texels of `format`, owned by `owner`.
  VkBufferView view(std::vector<vk::BufferView>& owner, VkBuffer buffer, VkFormat format) const;
  void record_raster(VkCommandBuffer cmd, const DrawSettings& settings) const;
  void record_resolve(VkCommandBuffer cmd, const Frame& fr, const Ray& ray) const;
  // The hardware raster's pipeline: filled or the wireframe's lines; with the face colours (mesh_faces.frag).
  vk::Pipeline make_draw_pipeline(bool wire, bool faces) const;
  // The texture's bindings in every set that reads it (and the textured draw's sets whole).
  void write_texture_sets();
  void make_shade_pipelines();

  const vk::Context& ctx_;
  RenderFrame frame_;
  int vertex_count_, triangle_count_;
  vk::Buffer triangles_, offsets_, fans_;
  vk::Buffer face_colours_;  // rgba8 a triangle, host-visible (set_face_colours)
  vk::Buffer uvs_;           // rg32f, 3 a triangle, host-visible (set_texture)
  vk::BufferView uv_texels_;
  vk::Image texture_;
  vk::Sampler sampler_;
  std::array<Frame, frames_in_flight> frames_;
  // The compute raster's buffers, shared by the frames in flight (each frame's first barrier orders its
  // writes after the previous frame's reads): per vertex, per pixel, and the deferred triangles.
  vk::Buffer screen_, clip_, visibility_, colour_, tile_list_, large_, dispatch_, shade_dispatch_;
  // Texel views of those buffers (after them: destroyed first): of the mesh's buffers, and of the buffers
  // sized by the image, remade with them.
  std::vector<vk::BufferView> views_, extent_views_;
  VkBufferView triangle_texels_ = VK_NULL_HANDLE, screen_texels_ = VK_NULL_HANDLE, clip_texels_ = VK_NULL_HANDLE;
  VkExtent2D visibility_extent_{0, 0};
  uint32_t large_threshold_ = 1024;  // measured: docs/PERFORMANCE.md
  VkDescriptorSet raster_set_ = VK_NULL_HANDLE, draw_set_ = VK_NULL_HANDLE;
  VkBufferView face_texels_ = VK_NULL_HANDLE;
  bool has_face_colours_ = false, has_texture_ = false;
  // Declared in creation order: members are destroyed in reverse, pipelines before their layouts.
  vk::DescriptorPool pool_;
  vk::DescriptorSetLayout normals_layout_, pick_layout_, resolve_layout_, project_layout_, raster_layout_, shade_layout_,
      draw_set_layout_, textured_set_layout_;
  vk::PipelineLayout normals_pipeline_layout_, pick_pipeline_layout_, resolve_pipeline_layout_, draw_layout_, textured_layout_,
      project_pipeline_layout_, raster_pipeline_layout_, shade_pipeline_layout_;
  vk::Pipeline normals_pipeline_, pick_pipeline_, resolve_pipeline_, fill_pipeline_, wire_pipeline_,
      project_pipeline_, raster_pipeline_, large_pipeline_, thin_pipeline_, tiles_pipeline_;
  // shade.comp's specialisations: [wireframe + 2 face colours + 4 texture] (made as a mesh needs them).
  std::array<vk::Pipeline, 8> shade_pipelines_;
  vk::Pipeline fill_faces_pipeline_;  // made by set_face_colours where the device allows it
  vk::Pipeline textured_pipeline_;    // made by set_texture
  VkRenderPass render_pass_ = VK_NULL_HANDLE;
  vk::QueryPool queries_;  // QUERIES_PER_FRAME timestamps per frame (shared.h)
};

// A frame that draws this mesh alone (tools and tests): record_compute, then record_fill for the compute
// raster or record_draw for the hardware one. The renderer and the settings must outlive the recorder.
FrameRecorder mesh_frame(MeshRenderer& renderer, const DrawSettings& settings);

}  // namespace engine

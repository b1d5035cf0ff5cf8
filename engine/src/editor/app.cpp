#include "engine/editor/app.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <fmt/format.h>
#include <imgui.h>
#include <malloc.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_vulkan.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <future>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <thread>

#include "arap/constraints.h"
#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "engine/editor/editor.h"
#include "engine/editor/frame_pacing.h"
#include "engine/editor/profiler.h"
#include "engine/editor/recovery.h"
#include "engine/editor/script.h"
#include "engine/render/heat_map.h"
#include "engine/render/mesh_renderer.h"
#include "engine/render/offscreen.h"
#include "engine/render/swapchain.h"
#include "engine/vk/check.h"
#include "engine/vk/pipeline.h"

namespace engine {

namespace {

namespace fs = std::filesystem;

Mods mods_of(int glfw_mods) {
  return {(glfw_mods & GLFW_MOD_SHIFT) != 0, (glfw_mods & GLFW_MOD_CONTROL) != 0, (glfw_mods & GLFW_MOD_ALT) != 0};
}

// One loaded mesh with its GPU side and its editor; replaced whole when another mesh is opened.
struct Session {
  std::string name;
  std::string path;  // the mesh file; empty for the bundled cactus
  std::unique_ptr<MeshRenderer> renderer;
  std::unique_ptr<Editor> editor;
  std::array<std::uint64_t, frames_in_flight> positions_version{};  // per frame slot: what it holds, + 1
  bool plain_arap_kept = false;  // the dense-mesh hint answered "keep plain ARAP" for this mesh
};

// A small file browser: the current folder, its subfolders, and the files with a mesh extension.
struct FileBrowser {
  fs::path folder = fs::current_path();
  std::string typed;
  std::string chosen;  // set when the user picks a file
  void draw(const std::vector<std::string>& extensions) {
    ImGui::TextWrapped("%s", folder.string().c_str());
    if (ImGui::BeginListBox("##files", ImVec2(-1, 150))) {
      if (ImGui::Selectable("..")) folder = folder.parent_path();
      std::error_code ec;
      std::vector<fs::directory_entry> entries;
      for (const auto& e : fs::directory_iterator(folder, fs::directory_options::skip_permission_denied, ec))
        entries.push_back(e);
      std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.path() < b.path(); });
      for (const auto& e : entries) {
        const std::string name = e.path().filename().string();
        if (e.is_directory(ec)) {
          if (ImGui::Selectable((name + "/").c_str())) folder = e.path();
          continue;
        }
        std::string ext = e.path().extension().string();
        for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (std::find(extensions.begin(), extensions.end(), ext) == extensions.end()) continue;
        if (ImGui::Selectable(name.c_str())) typed = e.path().string();
      }
      ImGui::EndListBox();
    }
  }
};

// Dear ImGui's context with its GLFW and Vulkan backends (and their descriptor pool): shut down in reverse
// order whatever happens, including a throw halfway through the set-up or from a script event.
class ImGuiLayer {
 public:
  ImGuiLayer(GLFWwindow* window, const vk::Context& ctx, VkRenderPass render_pass) : device_(ctx.device()) {
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    try {
      ImGui::GetIO().IniFilename = nullptr;
      ImGui::StyleColorsDark();
      if (window != nullptr) {  // headless: the app sets the display size and the time step itself
        glfw_ = ImGui_ImplGlfw_InitForVulkan(window, true);
        if (!glfw_) throw std::runtime_error("Dear ImGui's GLFW backend did not start");
      }
      const VkDescriptorPoolSize samplers{VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 16};
      pool_ = vk::make_descriptor_pool(device_, {&samplers, 1}, 16, VK_DESCRIPTOR_POOL_CREATE_FREE_DESCRIPTOR_SET_BIT);
      ImGui_ImplVulkan_InitInfo info{};
      info.Instance = ctx.instance();
      info.PhysicalDevice = ctx.physical_device();
      info.Device = device_;
      info.QueueFamily = ctx.queue_family();
      info.Queue = ctx.queue();
      info.DescriptorPool = pool_;
      info.MinImageCount = 2;
      info.ImageCount = 3;
      info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
      vulkan_ = ImGui_ImplVulkan_Init(&info, render_pass);
      if (!vulkan_) throw std::runtime_error("Dear ImGui's Vulkan backend did not start");
      ctx.immediate_submit([](VkCommandBuffer c) { ImGui_ImplVulkan_CreateFontsTexture(c); });
      ImGui_ImplVulkan_DestroyFontUploadObjects();
    } catch (...) {
      shutdown();
      throw;
    }
  }
  ~ImGuiLayer() { shutdown(); }
  ImGuiLayer(const ImGuiLayer&) = delete;
  ImGuiLayer& operator=(const ImGuiLayer&) = delete;

 private:
  void shutdown() {
    vkDeviceWaitIdle(device_);  // frames in flight may still read the backend's buffers
    if (vulkan_) ImGui_ImplVulkan_Shutdown();
    if (glfw_) ImGui_ImplGlfw_Shutdown();
    vulkan_ = glfw_ = false;
    if (ImGui::GetCurrentContext() != nullptr) ImGui::DestroyContext();
    pool_.reset();
  }
  VkDevice device_;
  vk::DescriptorPool pool_;
  bool glfw_ = false, vulkan_ = false;
};

// A combo box over an enum's values, labelled by their to_string names; true when the choice changed.
template <class Enum, std::size_t N>
bool combo(const char* label, int& index, const Enum (&values)[N]) {
  return ImGui::Combo(
      label, &index,
      [](void* data, int i, const char** out) {
        *out = to_string(static_cast<const Enum*>(data)[i]);
        return true;
      },
      const_cast<Enum*>(values), static_cast<int>(N));
}

class App {
 public:
  explicit App(const EditOptions& o) : options_(o) {}
  // Set-up, the frame loop, and the teardown; a throw from any of them still shuts everything down in
  // order (the members' destructors), ImGui first.
  int run() {
    setup();
    loop();
    return teardown();
  }

 private:
  void setup();
  void install_callbacks();
  void loop();
  int teardown();
  void open(const std::string& path);                   // synchronous (scripts); a failure keeps the session
  bool load_constraints_file(const std::string& path);  // false: error_ says why, the edits stay
  void install(const arap::LoadedMesh& loaded, const std::string& name, const std::string& path);
  void recovery_prompt();  // the question after a crash, until it is answered
  std::optional<PickHit> pick(double x, double y);
  Editor& editor() { return *session_.editor; }
  void panel();
  void overlays();
  void rigidity_legend(Editor& ed);
  bool run_script();  // false when the script asked to quit
  // ImGui::Button, which a script's press of the same label clicks as well (in the frame drawn after it).
  bool button(const char* label);
  bool radio(const char* label, bool active);  // ImGui::RadioButton, pressed as button() is
  bool checkbox(const char* label, bool& value);  // ImGui::Checkbox; a press toggles it
  bool section(const char* label, ImGuiTreeNodeFlags flags = 0);  // ImGui::CollapsingHeader; a press opens it
  bool take_press(const char* label, bool clicked);
  std::string press_;  // a script's press that no button has taken yet
  void screenshot_now(const std::string& path);

  // Declared in the order of their dependencies: destroyed in reverse, ImGui first and the window last.
  EditOptions options_;
  std::unique_ptr<Window> window_;
  std::shared_ptr<vk::ValidationLog> log_ = std::make_shared<vk::ValidationLog>();
  std::unique_ptr<vk::Context> ctx_;
  std::unique_ptr<SwapchainTarget> swapchain_;  // a window's, or
  std::unique_ptr<OffscreenTarget> offscreen_;  // headless
  RenderTarget* target_ = nullptr;              // whichever is in use
  bool offscreen_shot_ = false;                 // headless: a frame was drawn (and read back) since the screenshot's request
  Session session_;
  std::unique_ptr<ImGuiLayer> imgui_;
  int last_frame_ = 0;
  Raster raster_ = Raster::hardware;
  // What the last frame drew with: the pick of what is on screen follows that frame's camera.
  Raster drawn_raster_ = Raster::hardware;
  Camera drawn_camera_;
  VkExtent2D drawn_extent_{0, 0};
  std::string message_, error_;
  std::string pending_open_;
  std::future<arap::LoadedMesh> loading_;  // a mesh being read on another thread (the window stays live)
  std::string loading_name_;
  void finish_loading();
  FileBrowser browser_;
  char path_[512] = "";
  int turn_axis_ = 1;  // the panel's typed turn: about y by 90 degrees until changed
  double turn_degrees_ = 90;
  std::vector<ScriptEvent> script_;
  std::size_t next_event_ = 0;
  std::optional<std::chrono::steady_clock::time_point> settle_wait_since_;  // a wait_settled in progress
  long long frame_ = 0;
  double frame_ms_ = 0;
  std::vector<double> frame_times_;  // for the summary printed at exit: the frames drawn without pacing
  long long paced_frames_ = 0;       // the others (frame_pacing.h)
  // The frame pacing's inputs (frame_pacing.h), kept by the callbacks, the script and the frame loop.
  bool input_seen_ = true, solver_was_busy_ = false;
  unsigned buttons_down_ = 0;  // a bit per MouseButton held
  std::chrono::steady_clock::time_point last_input_ = std::chrono::steady_clock::now(), last_frame_start_ = last_input_;
  double frame_cost_s_ = 0;
  void note_input() { input_seen_ = true, last_input_ = std::chrono::steady_clock::now(); }
  // A GLFW callback's App, its input noted.
  static App* input_to(GLFWwindow* w) {
    App* app = static_cast<App*>(glfwGetWindowUserPointer(w));
    app->note_input();
    return app;
  }
  void note_button(MouseButton b, bool pressed) {
    const unsigned bit = 1u << static_cast<unsigned>(b);
    buttons_down_ = pressed ? buttons_down_ | bit : buttons_down_ & ~bit;
  }
  bool pace();
  Profiler live_{10.0};              // the profiler panel's last 10 s (and "record trace")
  bool clock_calibrated_ = false;    // the device's timestamps against steady_clock (Context::device_clock_offset)
  double clock_offset_ns_ = 0;
  bool show_profiler_ = false;
  bool show_panel_ = true;  // Tab hides it (and the profiler's), for a picture of the pose alone
  bool shot_bare_ = false;   // the panel's screenshots leave the panels out
  std::string trace_message_;
  void profiler_panel();
  void key(int glfw_key, Mods mods);  // P toggles the profiler panel; the rest goes to the editor
  bool has_screenshot() const { return swapchain_ ? swapchain_->has_screenshot() : offscreen_shot_ && !offscreen_->pixels().empty(); }
  std::string screenshot_path_;
  bool quit_ = false;
  std::unique_ptr<Autosave> autosave_;
  std::optional<Recovery> offered_;  // a crashed session's recovery file, until the user restores or discards it
};

void App::finish_loading() {
  try {
    const arap::LoadedMesh loaded = loading_.get();
    for (const auto& w : loaded.report.warnings) std::cerr << "arap: warning: " << w << '\n';
    install(loaded, loading_name_, loading_name_);
  } catch (const std::exception& e) {
    error_ = e.what();  // the current mesh and edits stay
  }
}

// The mesh at `path`, or the bundled cactus for an empty path; prints the loader's warnings.
arap::LoadedMesh load_for_editing(const std::string& path) {
  if (path.empty()) {
    const fs::path cactus = fs::path(ARAP_SOURCE_DIR) / "assets/cactus.obj";
    return fs::exists(cactus) ? arap::load_mesh(cactus) : arap::LoadedMesh{arap::make_cactus(), {}, nullptr};
  }
  arap::LoadedMesh loaded = arap::load_mesh(path);
  for (const auto& w : loaded.report.warnings) std::cerr << "arap: warning: " << w << '\n';
  return loaded;
}

void App::open(const std::string& path) {
  try {
    install(load_for_editing(path), path.empty() ? "cactus" : path, path);
  } catch (const std::exception& e) {
    error_ = e.what();
  }
}

void App::install(const arap::LoadedMesh& loaded, const std::string& name, const std::string& path) {
  const arap::Mesh& mesh = loaded.mesh;
  {
    // Build the new session completely before replacing the old one: a failure keeps the current edits.
    vkDeviceWaitIdle(ctx_->device());
    Session next;
    next.name = name;
    next.path = path;
    next.renderer = std::make_unique<MeshRenderer>(*ctx_, target_->render_pass(), mesh);
    next.renderer->set_face_colours(loaded.face_colours);
    const bool textured = next.renderer->set_texture(loaded.texture.get(), loaded.corner_uvs);
    next.editor = std::make_unique<Editor>(mesh, [this](double x, double y) { return pick(x, y); });
    next.editor->set_source(loaded.source);
    next.editor->set_solver_options(session_.editor ? session_.editor->solver_options() : options_.solver);
    next.editor->set_view_up(session_.editor ? session_.editor->view_up() : parse_up_axis(options_.up));
    next.editor->record_solver_spans(true);  // the profiler's solver track
    if (!options_.record_solve.empty()) next.editor->record_settled_solves(options_.record_solve);
    if (window_ && !options_.profiler) next.editor->set_settle_threads(1);  // a paced window (pace())
    session_ = std::move(next);
#if defined(__GLIBC__)
    // The old mesh's solver, factor and buffers are gone (hundreds of MB at 416k vertices): give the freed
    // heap back to the system rather than keep the resident memory of the largest mesh opened so far.
    malloc_trim(0);
#endif
    const Editor& ed = *session_.editor;
    std::vector<std::string> colours;
    if (ed.has_vertex_colours()) colours.emplace_back("vertex colours");
    if (ed.has_face_colours()) colours.emplace_back("face colours");
    if (ed.has_texture()) colours.push_back(fmt::format("a {}x{} texture", loaded.texture->width, loaded.texture->height));
    std::string listed;
    for (std::size_t k = 0; k < colours.size(); ++k) listed += (k == 0 ? ", " : k + 1 == colours.size() ? " and " : ", ") + colours[k];
    message_ = fmt::format("opened {} ({} vertices, {} triangles{})", name, mesh.vertex_count(), mesh.triangle_count(), listed);
    error_.clear();
    if (!textured)
      error_ = fmt::format("{}'s texture ({}x{}) is larger than {} draws ({} a side): drawn without it", name, loaded.texture->width,
                           loaded.texture->height, ctx_->properties().deviceName, ctx_->properties().limits.maxImageDimension2D);
  }
}

bool App::load_constraints_file(const std::string& path) {
  try {
    editor().set_constraints(arap::load_constraints(path, editor().mesh().positions));
    message_ = fmt::format("loaded {}", path);
    return true;
  } catch (const std::exception& e) {
    error_ = e.what();
    return false;
  }
}

std::optional<PickHit> App::pick(double x, double y) {
  if (!session_.renderer) return std::nullopt;
  if (drawn_raster_ == Raster::compute && session_.renderer->has_visibility()) {
    // What you see is what you pick: the triangle the last frame drew under the cursor.
    const Ray ray = drawn_camera_.ray(x, y, static_cast<int>(drawn_extent_.width), static_cast<int>(drawn_extent_.height));
    ctx_->immediate_submit([&](VkCommandBuffer c) {
      session_.renderer->record_pick_visible(c, last_frame_, static_cast<int>(std::floor(x)), static_cast<int>(std::floor(y)),
                                             ray);
    });
  } else {
    const Camera cam = session_.editor ? session_.editor->camera() : Camera{};
    const Ray ray = cam.ray(x, y, session_.editor->viewport_width(), session_.editor->viewport_height());
    ctx_->immediate_submit([&](VkCommandBuffer c) { session_.renderer->record_pick(c, last_frame_, ray, false); });
  }
  const PickResult r = session_.renderer->pick_result(last_frame_);
  if (!r.hit) return std::nullopt;
  return PickHit{r.triangle, r.vertex, r.position};
}

void App::screenshot_now(const std::string& path) {
  require_png_name(path);
  if (swapchain_) swapchain_->request_screenshot();
  screenshot_path_ = path;
}

// The heat map's colour bar: viridis from 0 (rigid) to the scale, and the scale's control.
void App::rigidity_legend(Editor& ed) {
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const ImVec2 at = ImGui::GetCursorScreenPos();
  const float w = 220.0f, h = 14.0f;
  constexpr int steps = 32;
  for (int k = 0; k < steps; ++k) {
    const std::array<float, 3> a = viridis(k / double(steps)), b = viridis((k + 1) / double(steps));
    draw->AddRectFilledMultiColor(ImVec2(at.x + w * k / steps, at.y), ImVec2(at.x + w * (k + 1) / steps, at.y + h),
                                  ImColor(a[0], a[1], a[2]), ImColor(b[0], b[1], b[2]), ImColor(b[0], b[1], b[2]),
                                  ImColor(a[0], a[1], a[2]));
  }
  ImGui::Dummy(ImVec2(w, h));
  ImGui::Text("0 (rigid)");
  ImGui::SameLine(w - 40.0f);
  ImGui::Text("%.3g", ed.rigidity_scale());
  bool automatic = ed.rigidity_scale_fixed() <= 0;
  if (ImGui::Checkbox("auto scale (99th percentile)", &automatic))
    ed.set_rigidity_scale(automatic ? 0.0 : std::max(ed.rigidity_scale(), 1e-9));
  if (!automatic) {
    float top = static_cast<float>(ed.rigidity_scale_fixed());
    if (ImGui::SliderFloat("scale", &top, 1e-4f, 10.0f, "%.3g", ImGuiSliderFlags_Logarithmic)) ed.set_rigidity_scale(top);
  }
}

void App::key(int glfw_key, Mods mods) {
  if (glfw_key == GLFW_KEY_P && !mods.ctrl && !mods.alt && !session_.editor->ui_wants_keyboard) {
    show_profiler_ = !show_profiler_;
    return;
  }
  if (glfw_key == GLFW_KEY_TAB && !mods.ctrl && !mods.alt && !session_.editor->ui_wants_keyboard) {
    show_panel_ = !show_panel_;
    return;
  }
  session_.editor->key(glfw_key, mods);
}

// The live figures of `arap profile` over the last 10 s, rolling graphs, and the trace of those 10 s.
void App::profiler_panel() {
  ImGui::SetNextWindowPos(ImVec2(static_cast<float>(target_->extent().width) - 10.0f, 10), ImGuiCond_FirstUseEver,
                          ImVec2(1, 0));  // by its top right corner
  ImGui::Begin("profiler (P)", &show_profiler_, ImGuiWindowFlags_AlwaysAutoResize);
  const nlohmann::json s = live_.summary();
  ImGui::Text("%d frames in the last 10 s", s["frames"].get<int>());
  ImGui::Text("frame: p50 %.1f, p95 %.1f, p99 %.1f, max %.1f ms", s["frame_ms"]["p50"].get<double>(),
              s["frame_ms"]["p95"].get<double>(), s["frame_ms"]["p99"].get<double>(), s["frame_ms"]["max"].get<double>());
  if (ImGui::BeginTable("parts", 4, ImGuiTableFlags_SizingFixedFit)) {  // p50s: the CPU's parts, the GPU's passes
    for (int k = 0; k < cpu_part_count; ++k) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::Text("CPU %s", cpu_part_names[k]);
      ImGui::TableNextColumn();
      ImGui::Text("%6.2f ms   ", s["cpu_ms"][cpu_part_names[k]].get<double>());
      ImGui::TableNextColumn();
      ImGui::Text("GPU %s", gpu_pass_names[k]);
      ImGui::TableNextColumn();
      ImGui::Text("%6.2f ms", s["gpu_ms"][gpu_pass_names[k]].get<double>());
    }
    ImGui::EndTable();
  }
  ImGui::Text("solver latency: p50 %.1f, p95 %.1f ms (%d inputs)", s["solver_latency_ms"]["p50"].get<double>(),
              s["solver_latency_ms"]["p95"].get<double>(), s["solver_latency_ms"]["count"].get<int>());
  ImGui::Text("settle latency: p50 %.0f, p95 %.0f ms (%d settled)", s["settle_latency_ms"]["p50"].get<double>(),
              s["settle_latency_ms"]["p95"].get<double>(), s["settle_latency_ms"]["count"].get<int>());
  ImGui::Text("solver: %.0f iterations per second while solving", s["solver_iterations_per_second"].get<double>());
  std::vector<float> cpu_ms, gpu_ms, latency;
  for (const FrameSample& f : live_.frames()) {
    cpu_ms.push_back(static_cast<float>(f.frame_ms));
    double g = 0;
    for (double v : f.gpu_ms) g += v;
    gpu_ms.push_back(static_cast<float>(g));
  }
  for (const Latency& l : live_.solver_latencies()) latency.push_back(static_cast<float>(l.ms));
  const auto plot = [](const char* label, const std::vector<float>& v) {
    if (!v.empty()) ImGui::PlotLines(label, v.data(), static_cast<int>(v.size()), 0, nullptr, 0.0f, FLT_MAX, ImVec2(300, 50));
  };
  plot("frame (CPU)", cpu_ms);
  plot("GPU passes", gpu_ms);
  plot("solver latency", latency);
  if (button("record trace (the last 10 s)")) {
    const std::string path = path_[0] != 0 && std::string(path_).ends_with(".json") ? std::string(path_) : "arap-trace.json";
    try {
      live_.write_trace(path);
      trace_message_ = fmt::format("wrote {} (open it in ui.perfetto.dev or chrome://tracing)", path);
    } catch (const std::exception& e) {
      trace_message_ = e.what();
    }
  }
  if (!trace_message_.empty()) ImGui::TextWrapped("%s", trace_message_.c_str());
  ImGui::End();
}

void App::recovery_prompt() {
  ImGui::SetNextWindowPos(ImVec2(420, 10), ImGuiCond_FirstUseEver);
  ImGui::Begin("restore?", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  const Recovery& r = *offered_;
  ImGui::Text("arap did not close normally while editing %s", r.mesh.empty() ? "the bundled cactus" : r.mesh.c_str());
  ImGui::Text("(saved %s). Restore its constraints, pose, solver settings and up axis?", r.saved.c_str());
  if (button("restore")) {
    const Recovery taken = std::move(*offered_);
    offered_.reset();
    if (taken.mesh != (session_.path.empty() ? std::string() : fs::absolute(session_.path).string())) open(taken.mesh);
    try {
      editor().restore_session(taken.session);
      editor().set_view_up(parse_up_axis(taken.up));
      message_ = fmt::format("restored the session saved at {}", taken.saved);
    } catch (const std::exception& e) {
      error_ = e.what();  // the file no longer fits the mesh: the current edits stay
    }
  }
  ImGui::SameLine();
  if (button("discard")) {
    remove_recovery(options_.recovery);
    offered_.reset();
  }
  ImGui::End();
}

bool App::section(const char* label, ImGuiTreeNodeFlags flags) {
  if (take_press(label, false)) ImGui::SetNextItemOpen(true);  // a script's press opens a collapsed section
  return ImGui::CollapsingHeader(label, flags);
}

bool App::button(const char* label) { return take_press(label, ImGui::Button(label)); }

bool App::radio(const char* label, bool active) { return take_press(label, ImGui::RadioButton(label, active)); }

bool App::checkbox(const char* label, bool& value) {
  if (ImGui::Checkbox(label, &value)) return true;
  if (!take_press(label, false)) return false;
  value = !value;
  return true;
}

bool App::take_press(const char* label, bool clicked) {
  if (press_ != label) return clicked;  // (no press pending is an empty press_, and no label is empty)
  press_.clear();
  return true;
}

// What the editor draws over the mesh, with or without the panel: the selection box or lasso and the locked axis.
void App::overlays() {
  const Editor& ed = *session_.editor;
  if (const std::vector<glm::dvec2> lasso = ed.selection_lasso(); lasso.size() >= 2) {
    std::vector<ImVec2> points;
    for (const glm::dvec2& p : lasso) points.emplace_back(static_cast<float>(p.x), static_cast<float>(p.y));
    ImGui::GetBackgroundDrawList()->AddPolyline(points.data(), static_cast<int>(points.size()), IM_COL32(255, 255, 255, 200),
                                                ImDrawFlags_Closed, 1.5f);
  }
  if (const auto box = ed.selection_box()) {
    const glm::dvec2 lo = glm::min(box->first, box->second), hi = glm::max(box->first, box->second);
    const ImVec2 a(static_cast<float>(lo.x), static_cast<float>(lo.y)), b(static_cast<float>(hi.x), static_cast<float>(hi.y));
    ImGui::GetBackgroundDrawList()->AddRectFilled(a, b, IM_COL32(255, 255, 255, 30));
    ImGui::GetBackgroundDrawList()->AddRect(a, b, IM_COL32(255, 255, 255, 200), 0.0f, 0, 1.5f);
  }
  if (const auto line = ed.axis_line()) {
    // The locked axis through the grabbed point, in the axis's conventional colour.
    static constexpr ImU32 colours[3] = {IM_COL32(230, 70, 70, 255), IM_COL32(90, 200, 90, 255), IM_COL32(80, 130, 240, 255)};
    ImGui::GetBackgroundDrawList()->AddLine(ImVec2(static_cast<float>(line->first.x), static_cast<float>(line->first.y)),
                                            ImVec2(static_cast<float>(line->second.x), static_cast<float>(line->second.y)),
                                            colours[ed.axis_lock()], 2.0f);
  }
}

void App::panel() {
  if (offered_) recovery_prompt();
  Editor& ed = *session_.editor;
  overlays();
  if (!show_panel_) return;  // (Tab: a picture of the pose alone)
  ImGui::SetNextWindowPos(ImVec2(10, 10), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(380, 0), ImGuiCond_FirstUseEver);
  ImGui::Begin("arap", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  ImGui::Text("%s", session_.name.c_str());
  ImGui::Text("%d vertices, %d triangles", ed.mesh().vertex_count(), ed.mesh().triangle_count());
  if (ed.axis_line())
    ImGui::Text("locked to the %c axis (%c again frees it)", "xyz"[ed.axis_lock()], "XYZ"[ed.axis_lock()]);
  ImGui::Text("frame %.1f ms, solver %.0f iterations/s", frame_ms_, ed.solver_iterations_per_second());
  const PassTimes gpu = session_.renderer->pass_times(last_frame_);
  if (raster_ == Raster::compute)
    ImGui::Text("GPU: normals %.2f, raster %.2f, shade %.2f, pick %.2f, panel %.2f ms", gpu.normals_ms, gpu.raster_ms,
                gpu.mesh_ms, gpu.pick_ms, gpu.overlay_ms);
  else
    ImGui::Text("GPU: normals %.2f, mesh %.2f, pick %.2f, panel %.2f ms", gpu.normals_ms, gpu.mesh_ms, gpu.pick_ms,
                gpu.overlay_ms);
  if (const PublishedPose* p = ed.last_pose()) {
    const double energy = p->energy.empty() ? 0.0 : p->energy.back();
    if (p->stop == SolveStop::converged && ed.settle_seconds() >= 0)
      ImGui::Text("settled: %d iterations, %.2f s after the last input, E = %.4g", p->iterations, ed.settle_seconds(), energy);
    else if (p->stop == SolveStop::cap)
      ImGui::TextColored(ImVec4(1, 0.7f, 0.3f, 1), "stopped at the safety cap of %d iterations (not converged), E = %.4g",
                         p->iterations, energy);
    else
      ImGui::Text("%s: %d iterations, %.2f s since the last input, E = %.4g", to_string(p->stop), p->iterations,
                  ed.seconds_since_input(), energy);
    if (const auto turning = ed.turn_progress())
      ImGui::Text("turning in steps of at most %.0f degrees: step %d of %d", Editor::max_turn_step_degrees, turning->first,
                  turning->second);
    ImGui::Text("%.1f ms per iteration, %.0f ms to prepare", p->last_iteration_ms, p->precompute_ms);
    if (p->energy.size() > 1) {
      std::vector<float> e(p->energy.begin(), p->energy.end());
      ImGui::PlotLines("energy", e.data(), static_cast<int>(e.size()), 0, nullptr, 0.0f, FLT_MAX, ImVec2(0, 60));
    }
  }
  ImGui::Text("solver: %s", ed.solver_busy() ? ed.solver_phase() : "idle");
  if (loading_.valid()) ImGui::Text("loading %s ... %c", loading_name_.c_str(), "|/-\\"[(frame_ / 8) % 4]);
  if (!ed.solver_error().empty()) ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "solver: %s", ed.solver_error().c_str());
  if (!session_.plain_arap_kept && suggests_smooth_rotations(ed.mesh().vertex_count(), ed.solver_options())) {
    ImGui::TextColored(ImVec4(1, 0.8f, 0.4f, 1), "a dense mesh: plain ARAP folds at its triangles' scale and settles slowly");
    if (button("use smooth rotations")) {
      arap::SolverOptions o = ed.solver_options();
      o.energy = arap::Energy::smooth_rotations;
      ed.set_solver_options(o);
    }
    ImGui::SameLine();
    if (button("keep plain ARAP")) session_.plain_arap_kept = true;
    ImGui::SameLine();
    ImGui::TextDisabled("(Solver > energy)");
  }

  if (section("Tools", ImGuiTreeNodeFlags_DefaultOpen)) {
    int tool = static_cast<int>(ed.tool());
    ImGui::RadioButton("drag (0)", &tool, 0);
    ImGui::SameLine();
    ImGui::RadioButton("fixed (1)", &tool, 1);
    ImGui::SameLine();
    ImGui::RadioButton("handle (2)", &tool, 2);
    ImGui::SameLine();
    ImGui::RadioButton("erase (3)", &tool, 3);
    ed.set_tool(static_cast<Tool>(tool));
    float radius = static_cast<float>(ed.brush_radius);
    if (ImGui::SliderFloat(ed.surface_brush ? "brush (1/1000 diagonal)" : "brush (px)", &radius, 1.0f, 200.0f))
      ed.brush_radius = radius;
    ImGui::Checkbox("surface distance", &ed.surface_brush);
    ImGui::SameLine();
    checkbox("box through the mesh", ed.box_through);
    ImGui::SameLine();
    checkbox("lasso (L)", ed.lasso);
    bool mirror = ed.mirror();
    if (checkbox("mirror (M)", mirror)) ed.set_mirror(mirror);
    if (ed.mirror()) {
      const Eigen::Vector3d& a = ed.mirror_map().axis();
      const int axis = std::abs(a.x()) >= std::abs(a.y()) && std::abs(a.x()) >= std::abs(a.z()) ? 0 : std::abs(a.y()) >= std::abs(a.z()) ? 1 : 2;
      ImGui::SameLine();
      ImGui::TextDisabled("across %c = %.4g: %.0f%% of the vertices paired", "xyz"[axis], ed.mirror_map().offset() * a[axis],
                          100.0 * ed.mirror_map().matched());
    }
    if (ed.tool() == Tool::paint_fixed || ed.tool() == Tool::paint_handle) {
      if (button("grow (+)")) ed.grow_region(1);
      ImGui::SameLine();
      if (button("shrink (-)")) ed.grow_region(-1);
      ImGui::SameLine();
      if (button("fill")) ed.grow_region(std::numeric_limits<int>::max());
      ImGui::SameLine();
      ImGui::TextDisabled(ed.tool() == Tool::paint_fixed ? "the fixed vertices" : "the handle group");
    }
    ImGui::Text("handle group %d of %d (%d vertices), %d fixed", ed.current_group() + 1, ed.handle_groups(),
                ed.group_size(ed.current_group()), ed.fixed_count());
    ImGui::SameLine();
    if (button("new group (N)")) ed.new_handle_group();
    if (const std::optional<Eigen::Vector3d> offset = ed.group_offset(ed.current_group())) {
      // Exact values for the group's move from rest (what a drag does by eye), taken on Enter: one undo step.
      // Rounding far below the mesh's size shows as 0, not as -5.55e-17.
      double typed[3];
      for (int k = 0; k < 3; ++k) typed[k] = std::abs((*offset)[k]) <= 1e-12 * ed.diagonal() ? 0.0 : (*offset)[k];
      ImGui::SetNextItemWidth(270);
      if (ImGui::InputScalarN("offset from rest", ImGuiDataType_Double, typed, 3, nullptr, nullptr, "%.5g",
                              ImGuiInputTextFlags_EnterReturnsTrue))
        ed.set_group_offset(ed.current_group(), Eigen::Vector3d(typed[0], typed[1], typed[2]));
      // An exact turn about a world axis through the group's centre: a drag turns only about the view axis.
      if (button("turn")) ed.turn_group(ed.current_group(), turn_axis_, turn_degrees_);
      ImGui::SameLine();
      ImGui::TextUnformatted("about");
      ImGui::SameLine();
      ImGui::SetNextItemWidth(50);
      ImGui::Combo("##turn axis", &turn_axis_, "x\0y\0z\0");
      ImGui::SameLine();
      ImGui::SetNextItemWidth(90);
      ImGui::InputDouble("degrees", &turn_degrees_, 0, 0, "%.4g");
    }
    if (button("undo")) ed.undo();
    ImGui::SameLine();
    if (button("redo")) ed.redo();
    ImGui::SameLine();
    if (button("reset pose")) ed.reset_pose();
    ImGui::SameLine();
    if (button("clear")) ed.clear_constraints();
    ImGui::Checkbox("wireframe (W)", &ed.wireframe);
    ImGui::SameLine();
    bool heat = ed.rigidity_map();
    if (ImGui::Checkbox("rigidity heat map (H)", &heat)) ed.set_rigidity_map(heat);
    if (ed.rigidity_map()) rigidity_legend(ed);
    if (ed.has_file_colours()) {
      bool colours = ed.file_colours();
      if (ImGui::Checkbox("the file's colours (V)", &colours)) ed.set_file_colours(colours);
    }
    // A Z-up file (CAD, scanners, Blender) stands upright with +z, and the orbit turns about its up axis.
    ImGui::Text("up:");
    for (const char* axis : {"+y", "+z", "+x", "-y", "-z", "-x"}) {
      ImGui::SameLine();
      if (radio(axis, up_axis_name(ed.view_up()) == axis)) ed.set_view_up(parse_up_axis(axis));
    }
    int raster = static_cast<int>(raster_);
    ImGui::Text("raster:");
    ImGui::SameLine();
    ImGui::RadioButton("compute", &raster, static_cast<int>(Raster::compute));
    ImGui::SameLine();
    ImGui::RadioButton("hardware", &raster, static_cast<int>(Raster::hardware));
    if (target_->can_fill()) raster_ = static_cast<Raster>(raster);
  }
  if (section("Solver")) {
    arap::SolverOptions o = ed.solver_options();
    const auto position = [](const auto& values, auto value) {
      return static_cast<int>(std::find(std::begin(values), std::end(values), value) - std::begin(values));
    };
    int energy = position(arap::energies, o.energy), weights = position(arap::weight_kinds, o.weights);
    bool changed = combo("energy", energy, arap::energies);
    changed |= combo("weights", weights, arap::weight_kinds);
    if (arap::energies[energy] == arap::Energy::smooth_rotations) {
      float alpha = static_cast<float>(o.smoothness);
      if (ImGui::SliderFloat("smoothness", &alpha, 0.0f, 1.0f, "%.3f", ImGuiSliderFlags_Logarithmic)) {
        o.smoothness = alpha;
        changed = true;
      }
    }
    changed |= ImGui::SliderInt("safety cap (iterations)", &o.max_iterations, 10, 100000, "%d", ImGuiSliderFlags_Logarithmic);
    float log_tol = static_cast<float>(std::log10(std::max(o.tolerance, 1e-12)));
    if (ImGui::SliderFloat("log10 tolerance", &log_tol, -12.0f, -1.0f)) {
      o.tolerance = std::pow(10.0, log_tol);
      changed = true;
    }
    changed |= ImGui::SliderInt("threads", &o.threads, 1, 8);
    int method = position(arap::accelerations, o.acceleration);
    if (combo("acceleration", method, arap::accelerations)) {
      o.acceleration = arap::accelerations[method];
      changed = true;
    }
    if (o.acceleration == arap::Acceleration::anderson || o.acceleration == arap::Acceleration::hybrid ||
        o.acceleration == arap::Acceleration::lbfgs)
      changed |= ImGui::SliderInt("history", &o.history, 1, 20);
    if (changed) {
      o.energy = arap::energies[energy];
      o.weights = arap::weight_kinds[weights];
      ed.set_solver_options(o);
    }
  }
  if (section("Files")) {
    browser_.draw({".obj", ".off", ".ply", ".stl", ".json"});
    if (!browser_.typed.empty()) {
      std::snprintf(path_, sizeof path_, "%s", browser_.typed.c_str());
      browser_.typed.clear();
    }
    ImGui::InputText("path", path_, sizeof path_);
    if (button("open mesh")) pending_open_ = path_;
    ImGui::SameLine();
    if (button("export pose")) {
      try {
        message_ = ed.export_pose(path_);
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    }
    if (button("save constraints")) {
      try {
        arap::save_constraints(path_, ed.constraints());
        message_ = fmt::format("wrote {}", path_);
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    }
    ImGui::SameLine();
    if (button("load constraints")) load_constraints_file(path_);
    ImGui::SameLine();
    if (button("screenshot")) {
      try {
        screenshot_now(path_[0] ? path_ : "arap-screenshot.png");
      } catch (const std::exception& e) {
        error_ = e.what();
      }
    }
    ImGui::SameLine();
    checkbox("without the panels", shot_bare_);
  }
  if (section("Bindings")) {
    ImGui::TextWrapped(
        "left-drag: orbit, or drag a handle group (alt: rotate it about its centre)\n"
        "X / Y / Z while dragging: move along (rotate about) that world axis; again: free\n"
        "right-drag or shift+left-drag: pan; wheel: zoom; F: frame the mesh\n"
        "1 / 2 / 3: paint fixed / handle / erase, 0 or Esc: drag; N: new handle group\n"
        "ctrl+left-drag while painting: a box of the vertices in view (all of them: box through the mesh)\n"
        "L: ctrl+left-drag draws a lasso, a free outline, instead of the box\n"
        "M: mirror: paint both sides, and drag a group's far side by the mirror image of the motion\n"
        "+ / - while painting: grow / shrink the fixed vertices or the handle group by a ring of edges\n"
        "ctrl+Z / ctrl+Y: undo / redo; R: reset pose; C: clear; W: wireframe; H: rigidity heat map\n"
        "V: the file's colours; P: the profiler; Tab: hide / show the panels\n"
        "drop a mesh file on the window to open it");
  }
  if (!message_.empty()) ImGui::TextWrapped("%s", message_.c_str());
  if (!error_.empty()) ImGui::TextColored(ImVec4(1, 0.3f, 0.3f, 1), "%s", error_.c_str());
  ImGui::End();
}

bool App::run_script() {
  while (next_event_ < script_.size()) {
    const ScriptEvent& e = script_[next_event_];
    if (e.frame >= 0 && frame_ < e.frame) return true;
    if (!screenshot_path_.empty()) return true;  // a screenshot in flight holds the script
    Editor& ed = *session_.editor;
    ++next_event_;
    if (e.type != EventType::wait_settled) note_input();
    switch (e.type) {
      case EventType::mouse_move:
        if (window_) glfwSetCursorPos(window_->handle(), e.x, e.y);  // ImGui polls the real cursor
        ed.mouse_move(e.x, e.y);
        break;
      case EventType::mouse_down:
      case EventType::mouse_up:
        note_button(e.button, e.type == EventType::mouse_down);
        ed.mouse_button(e.button, e.type == EventType::mouse_down, e.mods);
        break;
      case EventType::key:
        if (e.key < 0) ed.character(e.character);
        else key(e.key, e.mods);
        break;
      case EventType::scroll: ed.scroll(e.dy); break;
      case EventType::wait_solver:
        if (!ed.wait_solver(600.0)) throw std::runtime_error("script: the solver did not finish within 600 s");
        break;
      case EventType::wait_settled: {
        // Held here frame after frame (the frame loop draws on) until the solver is idle and its last pose taken.
        const auto now = std::chrono::steady_clock::now();
        if (!settle_wait_since_) settle_wait_since_ = now;
        if (!ed.poll_settled()) {
          if (now - *settle_wait_since_ > std::chrono::seconds(600))
            throw std::runtime_error("script: the solver did not settle within 600 s");
          --next_event_;
          return true;
        }
        settle_wait_since_.reset();
        break;
      }
      case EventType::screenshot: screenshot_now(e.path); return true;
      case EventType::export_pose: message_ = ed.export_pose(e.path); break;
      case EventType::save_constraints: arap::save_constraints(e.path, ed.constraints()); break;
      case EventType::open:
        open(e.path);  // a failure shows the error and keeps the session
        if (!error_.empty()) std::cerr << "arap: error: " << error_ << '\n';
        break;
      case EventType::load_constraints:
        if (!load_constraints_file(e.path)) std::cerr << "arap: error: " << error_ << '\n';
        break;
      case EventType::press:
        press_ = e.label;
        return true;  // the next events follow once this frame's panel has taken it
      case EventType::quit: return false;
    }
  }
  return true;
}

void App::setup() {
  // The input first, so that a bad mesh, constraints file or script is reported before any window opens.
  if (!options_.script.empty()) script_ = load_script(options_.script);
  else script_ = options_.events;
  if (!is_raster_name(options_.raster))
    throw std::runtime_error(fmt::format("raster '{}' is not one of compute, hardware, auto", options_.raster));
  std::optional<Recovery> restored;
  std::string mesh_path = options_.mesh;
  if (options_.restore) {
    if (options_.recovery.empty()) throw std::runtime_error("--restore needs a recovery file (autosave is off)");
    restored = load_recovery(options_.recovery);
    if (!mesh_path.empty() && fs::absolute(mesh_path).string() != restored->mesh)
      throw std::runtime_error(fmt::format("{}: the session edits {}, not {}", options_.recovery,
                                           restored->mesh.empty() ? "the bundled cactus" : restored->mesh, mesh_path));
    mesh_path = restored->mesh;
  } else if (!options_.recovery.empty() && fs::exists(options_.recovery) && !options_.headless && script_.empty()) {
    try {
      offered_ = load_recovery(options_.recovery);
    } catch (const std::exception& e) {
      std::cerr << "arap: warning: " << e.what() << " (not offered for restoring)\n";
    }
  }
  const arap::LoadedMesh first =
      options_.mesh_value ? arap::LoadedMesh{*options_.mesh_value, {}, nullptr} : load_for_editing(mesh_path);
  std::optional<arap::Constraints> constraints = options_.constraints_value;
  if (!options_.constraints.empty()) constraints = arap::load_constraints(options_.constraints, first.mesh.positions);

  if (options_.headless && script_.empty())
    throw std::runtime_error("a headless run needs a script (its input and its end)");
  if (!options_.headless) window_ = std::make_unique<Window>(options_.width, options_.height, "arap", options_.script.empty());
  vk::ContextOptions co;
  co.validation = options_.validation;
  co.log = log_;
  if (window_) {
    co.instance_extensions = Window::instance_extensions();
    co.swapchain = true;
    co.make_surface = [&](VkInstance instance) { return window_->create_surface(instance); };
  }
  ctx_ = std::make_unique<vk::Context>(co);
  raster_ = choose_raster(options_.raster, *ctx_);
  if (window_) {
    swapchain_ = std::make_unique<SwapchainTarget>(*ctx_, *window_);
    target_ = swapchain_.get();
  } else {
    offscreen_ = std::make_unique<OffscreenTarget>(*ctx_, static_cast<uint32_t>(options_.width), static_cast<uint32_t>(options_.height));
    // The readback stays on: it stands for the present, and llvmpipe may finish a frame's raster only
    // when a later command needs its image (cmd_bench_render.cpp).
    target_ = offscreen_.get();
  }
  if (raster_ == Raster::compute && !target_->can_fill()) {
    std::cerr << "arap: warning: this window's images take no transfers: the compute raster is off, the hardware one draws\n";
    raster_ = Raster::hardware;
  }
  install(first, mesh_path.empty() ? "cactus" : mesh_path, mesh_path);
  if (constraints) session_.editor->set_constraints(*constraints);
  if (restored) {
    session_.editor->restore_session(restored->session);
    session_.editor->set_view_up(parse_up_axis(restored->up));
    message_ = fmt::format("restored the session saved at {}", restored->saved);
  }
  if (!options_.recovery.empty()) autosave_ = std::make_unique<Autosave>(options_.recovery, std::chrono::seconds(2));
  if (options_.profiler) {
    const VkPhysicalDeviceProperties& p = ctx_->properties();
    VkPhysicalDeviceDriverProperties driver{};  // Vulkan 1.2, which the context requires
    driver.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
    VkPhysicalDeviceProperties2 p2{};
    p2.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
    p2.pNext = &driver;
    vkGetPhysicalDeviceProperties2(ctx_->physical_device(), &p2);
    std::string kind;
    for (const vk::DeviceReport& r : ctx_->device_reports())
      if (r.chosen) kind = r.type;
    options_.profiler->info["device"] = {
        {"name", p.deviceName}, {"driver", fmt::format("{} {}", driver.driverName, driver.driverInfo)}, {"kind", kind}};
    options_.profiler->info["raster"] = raster_ == Raster::compute ? "compute" : "hardware";
    options_.profiler->info["width"] = target_->extent().width;
    options_.profiler->info["height"] = target_->extent().height;
    options_.profiler->info["vertices"] = first.mesh.vertex_count();
    options_.profiler->info["triangles"] = first.mesh.triangle_count();
    options_.profiler->info["window"] = window_ != nullptr;
  }
  if (window_) install_callbacks();
  imgui_ = std::make_unique<ImGuiLayer>(window_ ? window_->handle() : nullptr, *ctx_, target_->render_pass());
}

void App::install_callbacks() {
  // Input: our GLFW callbacks first, then ImGui's backend, which chains to them. Each one counts as input
  // for the frame pacing.
  glfwSetWindowUserPointer(window_->handle(), this);
  glfwSetCursorPosCallback(window_->handle(), [](GLFWwindow* w, double x, double y) {
    App* app = input_to(w);
    // A script sets the cursor itself (for ImGui's polling) and tells the editor: the echo, which can come
    // a frame late, would put an older position between two of the script's (a lasso would double back).
    if (app->script_.empty()) app->session_.editor->mouse_move(x, y);
  });
  glfwSetMouseButtonCallback(window_->handle(), [](GLFWwindow* w, int button, int action, int mods) {
    const MouseButton b = button == GLFW_MOUSE_BUTTON_RIGHT    ? MouseButton::right
                          : button == GLFW_MOUSE_BUTTON_MIDDLE ? MouseButton::middle
                                                               : MouseButton::left;
    App* app = input_to(w);
    app->note_button(b, action == GLFW_PRESS);
    app->session_.editor->mouse_button(b, action == GLFW_PRESS, mods_of(mods));
  });
  glfwSetScrollCallback(window_->handle(), [](GLFWwindow* w, double, double dy) {
    App* app = input_to(w);
    app->session_.editor->scroll(dy);
  });
  glfwSetKeyCallback(window_->handle(), [](GLFWwindow* w, int key, int, int action, int mods) {
    App* app = input_to(w);  // releases too: ImGui's text fields follow them
    if (action == GLFW_PRESS) app->key(key, mods_of(mods));
  });
  glfwSetCharCallback(window_->handle(), [](GLFWwindow* w, unsigned int codepoint) {
    App* app = input_to(w);
    app->session_.editor->character(codepoint);
  });
  glfwSetDropCallback(window_->handle(), [](GLFWwindow* w, int count, const char** paths) {
    App* app = input_to(w);
    if (count > 0) app->pending_open_ = paths[0];
  });
  // A resize or an uncovered window needs a frame too.
  glfwSetFramebufferSizeCallback(window_->handle(), [](GLFWwindow* w, int, int) { input_to(w); });
  glfwSetWindowRefreshCallback(window_->handle(), [](GLFWwindow* w) { input_to(w); });
}

// Waits, if frame_pacing.h says so, for the time to draw the next frame (input ends the wait at once; the
// solver's state is looked at every 10 ms). Only a window's loop is paced: headless runs and `arap profile`
// draw frame after frame. Returns whether it waited.
bool App::pace() {
  if (!window_ || options_.profiler) return false;
  bool waited = false;
  for (;;) {
    const auto now = std::chrono::steady_clock::now();
    const auto seconds = [&](std::chrono::steady_clock::time_point t) { return std::chrono::duration<double>(now - t).count(); };
    PacingState s;
    s.input = input_seen_;
    s.pointer_down = buttons_down_ != 0;
    s.since_input_s = seconds(last_input_);
    s.solver_busy = session_.editor->solver_busy();
    s.solver_was_busy = solver_was_busy_;
    // A script's events other than wait_settled go frame by frame, as they always have.
    const bool script_due = next_event_ < script_.size() && script_[next_event_].type != EventType::wait_settled;
    s.other_work = script_due || loading_.valid() || !pending_open_.empty() || !screenshot_path_.empty() ||
                   !options_.screenshot.empty();
    s.since_frame_s = seconds(last_frame_start_);
    s.frame_cost_s = frame_cost_s_;
    const double wait = frame_wait(s);
    if (wait <= 0.0 || window_->should_close() || quit_) {
      session_.editor->set_interacting(full_rate(s));
      break;
    }
    waited = true;
    glfwWaitEventsTimeout(std::min(wait, 0.01));
  }
  input_seen_ = false;
  solver_was_busy_ = session_.editor->solver_busy();
  last_frame_start_ = std::chrono::steady_clock::now();
  return waited;
}

void App::loop() {
  bool screenshot_pending_quit = false;
  using Clock = ProfileClock;
  auto last = Clock::now();
  const auto since = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };
  FrameSample sample;  // this frame's, recorded once the next one starts (its frame_ms)
  bool have_sample = false;
  // The last frame's sample, to `now`, and the worker's spans so far: into the panel's profiler and
  // `arap profile`'s.
  const auto record = [&](Clock::time_point now) {
    if (have_sample) {
      sample.frame_ms = std::chrono::duration<double, std::milli>(now - sample.start).count();
      live_.add_frame(sample);
      if (options_.profiler) options_.profiler->add_frame(sample);
    }
    std::vector<SolverSpan> spans = session_.editor->take_solver_spans();
    if (options_.profiler) options_.profiler->add_spans(spans);
    live_.add_spans(std::move(spans));
  };
  while (!(window_ && window_->should_close()) && !quit_) {
    const auto loop_start = Clock::now();
    const bool paced = pace();
    const auto frame_start = Clock::now();
    record(paced ? loop_start : frame_start);  // the last frame's own time, not the wait for this one
    sample = FrameSample{};
    sample.frame = frame_;
    sample.start = frame_start;
    if (options_.profiler) sample.rss_mb = resident_mb(), sample.vulkan_objects = vk::live_objects();
    have_sample = true;

    if (window_) glfwPollEvents();
    if (!pending_open_.empty() && !loading_.valid()) {
      loading_name_ = std::exchange(pending_open_, {});
      loading_ = std::async(std::launch::async, [path = loading_name_] { return arap::load_mesh(path); });
    }
    if (loading_.valid() && loading_.wait_for(std::chrono::seconds(0)) == std::future_status::ready) finish_loading();
    const VkExtent2D extent = target_->extent();
    if (extent.width > 0) session_.editor->set_viewport(static_cast<int>(extent.width), static_cast<int>(extent.height));
    // Scripts start once the panel has been laid out (ImGui hides auto-sized windows in their first frame).
    const bool out_of_input = !window_ && next_event_ == script_.size() && screenshot_path_.empty();
    if ((!script_.empty() && frame_ >= 2 && !run_script()) || (options_.max_frames > 0 && frame_ >= options_.max_frames) ||
        out_of_input) {
      have_sample = false;  // this frame was not drawn
      break;
    }
    Editor& ed = *session_.editor;  // a script may have opened another mesh
    if (autosave_ && !offered_) {  // (not while a crashed session's file waits for the user's answer)
      autosave_->update(ed, session_.path);
      if (!autosave_->error().empty()) error_ = "autosave: " + autosave_->error();
    }
    if (!options_.screenshot.empty() && !screenshot_pending_quit && frame_ > 2 && !ed.solver_busy()) {
      ed.wait_solver(600.0);
      screenshot_now(options_.screenshot);
      screenshot_pending_quit = true;
    }
    sample.cpu_ms[0] = since(frame_start);
    auto t = Clock::now();
    ed.update();
    sample.cpu_ms[1] = since(t);
    sample.posted = ed.request_id();
    if (const PublishedPose* p = ed.last_pose()) {
      sample.shown = p->request_id;
      sample.iterations = p->iterations;
      sample.energy = p->energy.empty() ? 0.0 : p->energy.back();
      sample.stop = p->stop;
    }

    t = Clock::now();
    ImGui_ImplVulkan_NewFrame();
    if (window_) {
      ImGui_ImplGlfw_NewFrame();
    } else {
      ImGuiIO& io = ImGui::GetIO();
      io.DisplaySize = ImVec2(static_cast<float>(extent.width), static_cast<float>(extent.height));
      io.DeltaTime = 1.0f / 60.0f;
    }
    ImGui::NewFrame();
    panel();
    if (show_profiler_ && show_panel_) profiler_panel();
    ImGui::Render();
    if (!press_.empty())  // (after Render, which closes ImGui's frame)
      throw std::runtime_error(fmt::format("script: the panel shows no button '{}' (a collapsed section's are hidden)",
                                           std::exchange(press_, {})));
    ed.ui_wants_mouse = ImGui::GetIO().WantCaptureMouse && script_.empty();
    ed.ui_wants_keyboard = ImGui::GetIO().WantCaptureKeyboard && script_.empty();
    sample.cpu_ms[2] = since(t);

    const Camera cam = ed.camera();
    DrawSettings draw;
    draw.raster = raster_;
    draw.wireframe = ed.wireframe;
    draw.face_colours = ed.face_colours_shown();
    draw.texture = ed.texture_shown();
    double record_ms = 0;  // the recorder's callbacks; the rest of draw_frame is submit, wait and present
    FrameRecorder recorder;
    recorder.before_pass = [&](VkCommandBuffer c, int f) {
      const auto r0 = Clock::now();
      const VkExtent2D e = target_->extent();
      draw.look_through(cam, static_cast<double>(e.width) / std::max(e.height, 1u));
      draw.extent = e;
      draw.positions_changed = session_.positions_version[f] != ed.positions_version() + 1;
      if (draw.positions_changed) {
        std::memcpy(session_.renderer->positions(f), ed.positions().data(), ed.positions().size() * sizeof(float));
        session_.positions_version[f] = ed.positions_version() + 1;  // + 1: 0 means never written
      }
      std::memcpy(session_.renderer->flags(f), ed.flags().data(), ed.flags().size() * sizeof(uint32_t));
      session_.renderer->record_compute(c, f, draw);
      last_frame_ = f;
      drawn_raster_ = draw.raster;
      drawn_camera_ = cam;
      drawn_extent_ = e;
      record_ms += since(r0);
    };
    if (draw.raster == Raster::compute)
      recorder.fill = [&](VkCommandBuffer c, int f, const FrameImage& image) {
        const auto r0 = Clock::now();
        session_.renderer->record_fill(c, f, draw, image);
        record_ms += since(r0);
      };
    recorder.in_pass = [&](VkCommandBuffer c, int f) {
      const auto r0 = Clock::now();
      session_.renderer->record_draw(c, f, draw);
      session_.renderer->record_overlay_begin(c, f);
      // A screenshot "without the panels" leaves ImGui out of the frame it reads (the button was built in it).
      if (!(shot_bare_ && !screenshot_path_.empty())) ImGui_ImplVulkan_RenderDrawData(ImGui::GetDrawData(), c);
      session_.renderer->record_overlay_end(c, f);
      record_ms += since(r0);
    };
    t = Clock::now();
    const bool drawn = target_->draw_frame(recorder, {0.16f, 0.17f, 0.20f});
    frame_cost_s_ = since(frame_start) / 1000.0;
    sample.cpu_ms[3] = record_ms;
    sample.cpu_ms[4] = std::max(0.0, since(t) - record_ms);
    if (drawn) {
      const PassTimes gpu = session_.renderer->pass_times(last_frame_);
      sample.gpu_ms = {gpu.normals_ms, gpu.raster_ms, gpu.mesh_ms, gpu.pick_ms, gpu.overlay_ms};
      if (frame_ % 30 == 0) clock_calibrated_ = ctx_->device_clock_offset(clock_offset_ns_);  // drift: now and then
      if (clock_calibrated_)
        for (std::size_t k = 0; k < gpu.begin_ticks.size(); ++k)
          if (gpu.begin_ticks[k] != 0)
            sample.gpu_start_ns[k] =
                static_cast<double>(gpu.begin_ticks[k]) * ctx_->properties().limits.timestampPeriod + clock_offset_ns_;
      ++frame_;
      if (offscreen_ && !screenshot_path_.empty()) offscreen_shot_ = true;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));  // minimised
    }
    if (!screenshot_path_.empty() && has_screenshot()) {
      if (swapchain_)
        write_png(screenshot_path_, swapchain_->screenshot(), swapchain_->screenshot_extent().width,
                  swapchain_->screenshot_extent().height);
      else
        write_png(screenshot_path_, offscreen_->pixels(), target_->extent().width, target_->extent().height);
      offscreen_shot_ = false;
      message_ = fmt::format("wrote {}", screenshot_path_);
      screenshot_path_.clear();
      if (screenshot_pending_quit) quit_ = true;
    }
    const auto now = Clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last).count();
    frame_ms_ = 0.9 * frame_ms_ + 0.1 * (paced ? 1000.0 * frame_cost_s_ : ms);  // a paced frame's time includes its wait
    if (paced) ++paced_frames_;
    else if (frame_times_.size() < 100000) frame_times_.push_back(ms);
    last = now;
  }
  record(Clock::now());  // the last frame, up to now
  if (options_.profiler) {
    have_sample = false;
    session_.editor->wait_solver(5.0);
    record(Clock::now());  // the spans of a solve that was still running
  }
}

int App::teardown() {
  if (autosave_) {  // a normal exit: nothing to recover
    autosave_->finish();
    if (!offered_) remove_recovery(autosave_->path());
  }
  const char* who = options_.profiler ? "arap profile" : "arap edit";  // the exit summary's prefix
  if (!frame_times_.empty()) {
    const Percentiles t = percentiles(frame_times_);
    const std::string paced = paced_frames_ > 0 ? fmt::format(" (and {} paced while settling or idle)", paced_frames_) : "";
    std::cerr << fmt::format("{}: {} frames{} on {}, frame time median {:.1f} ms, p95 {:.1f} ms; solver {:.0f} iterations/s\n",
                             who, t.count, paced, ctx_->properties().deviceName, t.p50, t.p95,
                             session_.editor->solver_iterations_per_second());
    if (!session_.editor->solver_error().empty()) std::cerr << who << ": solver: " << session_.editor->solver_error() << '\n';
    if (const PublishedPose* p = session_.editor->last_pose())
      std::cerr << fmt::format("{}: last pose: request {}, {} iterations, {}, energy {}\n", who, p->request_id, p->iterations,
                               to_string(p->stop), arap::to_string(session_.editor->solver_options().energy));
    std::vector<double> settle = session_.editor->settle_history();
    if (!settle.empty()) {
      const double last = settle.back();
      std::sort(settle.begin(), settle.end());
      std::cerr << fmt::format(
          "{}: settled {} times; from the last input to the settled pose: median {:.3f} s, max {:.3f} s, last {:.3f} s\n", who,
          settle.size(), settle[settle.size() / 2], settle.back(), last);
    }
  }
  // In order, so that the messages of destruction (leaks) are counted before the verdict.
  imgui_.reset();
  session_ = {};
  target_ = nullptr;
  swapchain_.reset();
  offscreen_.reset();
  ctx_.reset();
  if (log_->errors + log_->warnings > 0) {
    std::cerr << fmt::format("arap: {} Vulkan validation errors and {} warnings\n", log_->errors.load(), log_->warnings.load());
    return 1;
  }
  return 0;
}

}  // namespace

int run_editor(const EditOptions& options) {
  App app(options);
  return app.run();
}

}  // namespace engine

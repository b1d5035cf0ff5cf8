// `arap profile MESH`: the editor's own frame loop (engine::run_editor, as `arap edit` runs it) on the
// offscreen target or in a window, driven by a script, with every frame and the solver thread recorded:
// a summary on standard output, and optionally the JSON report, a CSV row per frame, a Chrome trace and
// a plot.
#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <thread>

#include "arap/atomic_write.h"
#include "arap/diagnostics.h"
#include "bench.h"
#include "commands.h"
#include "engine/editor/app.h"
#include "engine/render/camera.h"

namespace arap::cli {

namespace {

void add_event(std::vector<engine::ScriptEvent>& events, int frame, engine::EventType type, double x = 0, double y = 0,
               std::string path = {}) {
  engine::ScriptEvent e;
  e.frame = frame;
  e.type = type;
  e.x = x, e.y = y;
  e.path = std::move(path);
  events.push_back(std::move(e));
}

// The distance along the ray (o, unit d) to the nearest triangle not around vertex `skip`; infinity if none.
double nearest_hit(const Mesh& mesh, const Eigen::Vector3d& o, const Eigen::Vector3d& d, int skip = -1) {
  double nearest = std::numeric_limits<double>::infinity();
  for (int f = 0; f < mesh.triangle_count(); ++f) {
    const auto corner = [&](int k) { return mesh.triangles(f, k); };
    if (corner(0) == skip || corner(1) == skip || corner(2) == skip) continue;
    // Moller-Trumbore.
    const Eigen::Vector3d a = mesh.positions.row(corner(0)), e1 = mesh.positions.row(corner(1)).transpose() - a,
                          e2 = mesh.positions.row(corner(2)).transpose() - a, q = d.cross(e2), s = o - a;
    const double det = e1.dot(q);
    if (std::abs(det) < 1e-300) continue;
    const double u = s.dot(q) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d r = s.cross(e1);
    const double w = d.dot(r) / det;
    if (w < 0 || u + w > 1) continue;
    const double t = e2.dot(r) / det;
    if (t > 0) nearest = std::min(nearest, t);
  }
  return nearest;
}

// The handle vertex to press on: the nearest the camera of the 64 nearest that the editor will take
// (Editor::pick_near): on a triangle, and nothing nearer than it by a fiftieth of the mesh on the ray through
// its pixel's centre, where the press goes, nor, if some vertex allows, on the ray to the vertex itself. A
// pyramid's one handle at the back of its base, or a half tube's rim seen from the front, is hidden, and a
// press there would orbit instead of drag.
int visible_handle(const std::string& name, const Mesh& mesh, const std::vector<int>& handles, const engine::Camera& camera,
                   int width, int height, const std::function<glm::dvec2(const glm::dvec3&)>& pixel) {
  const glm::dvec3 toward_eye = camera.eye - camera.target;
  std::vector<char> used(static_cast<std::size_t>(mesh.vertex_count()), 0);
  for (int f = 0; f < mesh.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) used[static_cast<std::size_t>(mesh.triangles(f, k))] = 1;
  std::vector<std::pair<double, int>> nearest;
  for (int v : handles)
    if (used[static_cast<std::size_t>(v)])
      nearest.emplace_back(-glm::dot(glm::dvec3(mesh.positions(v, 0), mesh.positions(v, 1), mesh.positions(v, 2)), toward_eye), v);
  std::stable_sort(nearest.begin(), nearest.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  const double slack = 0.02 * (mesh.positions.colwise().maxCoeff() - mesh.positions.colwise().minCoeff()).norm();
  const Eigen::Vector3d eye(camera.eye.x, camera.eye.y, camera.eye.z);
  int at_its_pixel = -1;  // the first that only the ray through its pixel's centre sees
  for (std::size_t k = 0; k < std::min<std::size_t>(nearest.size(), 64); ++k) {
    const int v = nearest[k].second;
    const Eigen::Vector3d p = mesh.positions.row(v).transpose();
    const double distance = (p - eye).norm();
    const glm::dvec2 at = glm::floor(pixel({p.x(), p.y(), p.z()})) + 0.5;
    if (!(at.x > 0 && at.y > 0 && at.x < width && at.y < height)) continue;
    const engine::Ray ray = camera.ray(at.x, at.y, width, height);
    if (nearest_hit(mesh, eye, {ray.direction.x, ray.direction.y, ray.direction.z}) < distance - slack) continue;
    // The compute raster's pick reads the pixel, the hardware raster's casts the ray to the vertex itself.
    if (nearest_hit(mesh, eye, (p - eye) / distance, v) >= distance - slack) return v;
    if (at_its_pixel < 0) at_its_pixel = v;
  }
  if (at_its_pixel >= 0) return at_its_pixel;
  throw Error(fmt::format("{}: the default drag needs a handle vertex in view of the default camera, and the mesh hides "
                          "them: give --script, or --constraints with another handle",
                          name));
}

// The default drag: press on the handle vertex visible_handle chooses in frame `first`, then move it along a
// circle of radius 0.2 x the bounding-box diagonal in the camera plane, one step per frame, in bursts of 60
// frames with 30 still frames after each (where the solver may settle), and release it in frame `end - 1`.
void circle_drag(std::vector<engine::ScriptEvent>& events, const std::string& name, const Mesh& mesh,
                 const std::vector<int>& handles, int first, int end, int width, int height, const engine::ViewBasis& basis) {
  const MeshStats s = compute_stats(mesh);
  const glm::dvec3 lo(s.bbox_min.x(), s.bbox_min.y(), s.bbox_min.z()), hi(s.bbox_max.x(), s.bbox_max.y(), s.bbox_max.z());
  const engine::Camera camera = engine::default_camera(lo, hi, basis);
  const glm::dmat4 vp = camera.view_projection(static_cast<double>(width) / height);
  const auto pixel = [&](const glm::dvec3& p) {
    const glm::dvec4 c = vp * glm::dvec4(p, 1.0);
    return glm::dvec2((c.x / c.w * 0.5 + 0.5) * width, (c.y / c.w * 0.5 + 0.5) * height);
  };
  const int grab = visible_handle(name, mesh, handles, camera, width, height, pixel);
  const glm::dvec3 p(mesh.positions(grab, 0), mesh.positions(grab, 1), mesh.positions(grab, 2));
  const glm::dvec3 right = camera.right(), up = camera.screen_up();
  const double radius = 0.2 * glm::distance(lo, hi);
  // The centre of the vertex's pixel: a ray exactly through a vertex at a silhouette can pass every triangle.
  const glm::dvec2 start = glm::floor(pixel(p)) + 0.5;
  add_event(events, first, engine::EventType::mouse_move, start.x, start.y);
  add_event(events, first, engine::EventType::mouse_down);
  const auto moving = [&](int f) { return (f - first - 1) % 90 < 60; };
  int steps = 0;
  for (int f = first + 1; f < end - 1; ++f) steps += moving(f);
  int step = 0;
  for (int f = first + 1; f < end - 1; ++f) {
    if (!moving(f)) continue;
    const double a = 2.0 * M_PI * ++step / std::max(steps, 1);
    const glm::dvec2 q = pixel(p + radius * (std::sin(a) * right + (1.0 - std::cos(a)) * up));
    add_event(events, f, engine::EventType::mouse_move, start.x + (q.x - pixel(p).x), start.y + (q.y - pixel(p).y));
  }
  add_event(events, end - 1, engine::EventType::mouse_up);
}

Constraints constraints_of(const Protocol& p, const Mesh& mesh) {
  Constraints c;
  c.fixed = p.fixed;
  for (int v : p.handles) c.handles.push_back({v, mesh.positions.row(v).transpose()});
  return c;
}

// tools/soak's script: the meshes in turn, another every `open_every` frames, and within each a new
// constraint set every `constraints_every` frames (the bench protocol's shares varied, fixed at the top or
// the bottom; files written into `folder`), with the circle drag on its handles.
std::vector<engine::ScriptEvent> soak_script(const std::vector<std::string>& specs, const std::vector<Mesh>& meshes, int frames,
                                             int open_every, int constraints_every, int width, int height,
                                             const std::filesystem::path& folder, const engine::ViewBasis& basis) {
  constexpr int shares[][2] = {{5, 2}, {10, 3}, {3, 1}, {8, 4}};
  std::vector<engine::ScriptEvent> events;
  add_event(events, 2, engine::EventType::wait_solver);
  for (int first = 3, block = 0; first + 10 < frames; first += constraints_every, ++block) {
    const int period = (first - 3) / open_every;
    const std::size_t m = static_cast<std::size_t>(period) % meshes.size();
    if ((first - 3) % open_every == 0 && first > 3) add_event(events, first, engine::EventType::open, 0, 0, specs[m]);
    const int* share = shares[block % 4];
    const Protocol p = protocol(meshes[m], share[0], share[1], block % 2 == 1);
    const auto file = folder / fmt::format("mesh{}-block{}.json", m, block);
    save_constraints(file, constraints_of(p, meshes[m]));
    add_event(events, first, engine::EventType::load_constraints, 0, 0, file.string());
    circle_drag(events, specs[m], meshes[m], p.handles, first + 1, std::min(first + constraints_every, frames), width, height, basis);
  }
  add_event(events, frames, engine::EventType::quit);
  return events;
}

// The soak's verdict: per mesh, the resident memory and the Vulkan objects at the end of each of its
// periods; fails when a later period ends above the first one's objects, or 10% + 16 MB above its memory.
bool soak_verdict(const engine::Profiler& profiler, const std::vector<std::string>& specs, int open_every) {
  std::map<std::size_t, std::pair<double, long>> first;
  bool flat = true;
  const auto& frames = profiler.frames();
  std::cout << "  soak: resident memory and Vulkan objects at the end of each mesh's period\n";
  for (long long end = 3 + open_every - 1;; end += open_every) {
    const long long last = std::min<long long>(end, frames.back().frame);
    const auto it = std::find_if(frames.rbegin(), frames.rend(), [&](const engine::FrameSample& f) { return f.frame <= last; });
    if (it == frames.rend()) break;
    const std::size_t m = static_cast<std::size_t>((last - 3) / open_every) % specs.size();
    const bool seen = first.count(m) != 0;
    if (!seen) first[m] = {it->rss_mb, it->vulkan_objects};
    const bool grew = seen && (it->vulkan_objects > first[m].second || it->rss_mb > 1.1 * first[m].first + 16.0);
    flat = flat && !grew;
    std::cout << fmt::format("    frame {:>6}: {:<28} {:8.1f} MB, {:5} objects{}\n", last, specs[m], it->rss_mb,
                             it->vulkan_objects, grew ? "  GREW" : "");
    if (last == frames.back().frame) break;
  }
  return flat;
}

}  // namespace

void add_profile(CLI::App& app) {
  struct Options {
    std::string mesh, script, constraints, out, trace, csv, plot, record_solve, raster = "auto", up = "y";
    int frames = 600, width = 1280, height = 720;
    std::vector<std::string> soak;
    int open_every = 5000, constraints_every = 500;
    bool window = false, validation = false;
    SolverOptions solver = engine::EditOptions{}.solver;
    SolverNames names;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "profile", "Profile the editor's frame loop on a scripted drag: frame times, GPU passes, solver latency");
  cmd->add_option("mesh", o->mesh, "Mesh file, or NAME[.subK] from assets/external/ (as arap bench)")->required();
  cmd->add_option("--frames", o->frames, "Frames to run (default 600)")->check(CLI::Range(8, 1000000));
  cmd->add_option("--width", o->width, "Image width")->check(CLI::Range(64, 8192));
  cmd->add_option("--height", o->height, "Image height")->check(CLI::Range(64, 8192));
  add_raster_option(*cmd, o->raster);
  add_up_option(*cmd, o->up);
  cmd->add_option("--script", o->script,
                  "Input events JSON (as arap edit --script); the run ends when it quits, runs out or reaches --frames. Default: press on the handle and drag it "
                  "around a circle of 0.2 x the diagonal, 60 frames moving and 30 still in turn");
  cmd->add_option("--constraints", o->constraints,
                  "Constraints JSON; default: the bench protocol's (lowest 5% in y fixed, highest 2% a handle at rest)");
  cmd->add_option("--out", o->out, "Write the report as JSON");
  cmd->add_option("--trace", o->trace, "Write a Chrome trace (JSON: ui.perfetto.dev, chrome://tracing)");
  cmd->add_option("--csv", o->csv, "Write a row per frame");
  cmd->add_option("--plot", o->plot, "Write a plot of the frame times and solver latencies (.png)");
  cmd->add_option("--record-solve", o->record_solve,
                  "As arap edit --record-solve: each settled solve's start pose and constraints in PREFIX.off and PREFIX.json")
      ->type_name("PREFIX");
  cmd->add_flag("--window", o->window, "In a window (needs a display) instead of the offscreen image");
  cmd->add_flag("--validation", o->validation, "Vulkan validation layers on; any message fails the run");
  cmd->add_option("--soak", o->soak,
                  "tools/soak: open these meshes in turn with MESH, another every --open-every frames, with new "
                  "constraints every --constraints-every frames and a drag on each; fails if memory or Vulkan objects grow");
  cmd->add_option("--open-every", o->open_every, "--soak: frames per mesh (default 5000)")->check(CLI::Range(100, 1000000));
  cmd->add_option("--constraints-every", o->constraints_every, "--soak: frames per constraint set (default 500)")
      ->check(CLI::Range(50, 1000000));
  add_solver_options(*cmd, o->solver, o->names);
  cmd->callback([o] {
    apply_names(o->solver, o->names);
    for (const std::string* out : {&o->out, &o->trace, &o->csv, &o->plot})
      if (!out->empty()) require_writable(*out);  // before the run, not after it
    const Mesh mesh = resolve_mesh(o->mesh);
    engine::EditOptions e;
    e.mesh = o->mesh;
    e.mesh_value = mesh;
    e.width = o->width, e.height = o->height;
    e.raster = o->raster;
    e.up = o->up;
    const engine::ViewBasis basis = engine::parse_up_axis(o->up);
    e.solver = o->solver;
    e.record_solve = o->record_solve;
    e.headless = !o->window;
    e.validation = o->validation || std::getenv("ARAP_VALIDATION") != nullptr;
    if (!o->constraints.empty()) {
      e.constraints_value = load_constraints(o->constraints, mesh.positions);
    } else {
      e.constraints_value = constraints_of(protocol(mesh), mesh);
    }
    std::vector<std::string> soak_specs;
    std::filesystem::path soak_folder;
    if (!o->soak.empty()) {
      if (!o->script.empty() || !o->constraints.empty()) throw Error("--soak makes its own script and constraints");
      soak_specs = {o->mesh};
      soak_specs.insert(soak_specs.end(), o->soak.begin(), o->soak.end());
      std::vector<Mesh> meshes = {mesh};
      for (std::size_t k = 1; k < soak_specs.size(); ++k) {
        if (!std::filesystem::is_regular_file(soak_specs[k])) throw Error(fmt::format("{}: --soak needs mesh files", soak_specs[k]));
        meshes.push_back(load_mesh(soak_specs[k]).mesh);
      }
      if (!std::filesystem::is_regular_file(o->mesh)) throw Error(fmt::format("{}: --soak needs mesh files", o->mesh));
      soak_folder = std::filesystem::temp_directory_path() / fmt::format("arap-soak-{}", ::getpid());
      std::filesystem::create_directories(soak_folder);
      e.events = soak_script(soak_specs, meshes, o->frames, o->open_every, o->constraints_every, o->width, o->height, soak_folder,
                             basis);
    } else if (!o->script.empty()) {
      e.script = o->script;
      e.max_frames = o->frames;  // a script that never quits still ends
    } else {
      if (e.constraints_value->handles.empty()) throw Error(fmt::format("{}: the default drag needs a handle", o->constraints));
      e.events.clear();
      add_event(e.events, 2, engine::EventType::wait_solver);
      circle_drag(e.events, o->mesh, mesh, e.constraints_value->handle_vertices(), 3, o->frames, o->width, o->height, basis);
      add_event(e.events, o->frames, engine::EventType::quit);
    }
    engine::Profiler profiler(0, !o->trace.empty());  // the solver's spans only for the trace
    e.profiler = &profiler;
    const int code = run_editor_reporting(e);  // the report still comes when validation complained
    nlohmann::json report = profiler.summary();
    report.update(profiler.info);
    report["mesh"] = o->mesh;
    report["cpus"] = std::thread::hardware_concurrency();
    report["solver"] = {{"energy", to_string(o->solver.energy)},
                        {"acceleration", to_string(o->solver.acceleration)},
                        {"threads", o->solver.threads},
                        {"tolerance", o->solver.tolerance}};
    const auto& f = report["frame_ms"];
    std::cout << fmt::format(
        "{}: {} frames at {}x{} on {} ({} raster)\n"
        "  frame time: p50 {:.1f} ms, p95 {:.1f} ms, p99 {:.1f} ms, max {:.1f} ms\n",
        o->mesh, report["frames"].get<int>(), o->width, o->height, report["device"]["name"].get<std::string>(),
        report["raster"].get<std::string>(), f["p50"].get<double>(), f["p95"].get<double>(), f["p99"].get<double>(),
        f["max"].get<double>());
    std::string cpu = "  CPU p50:", gpu = "  GPU p50:";
    for (const char* part : engine::cpu_part_names) cpu += fmt::format(" {} {:.2f}", part, report["cpu_ms"][part].get<double>());
    for (const char* pass : engine::gpu_pass_names) gpu += fmt::format(" {} {:.2f}", pass, report["gpu_ms"][pass].get<double>());
    std::cout << cpu << " ms\n" << gpu << " ms\n";
    const auto& sl = report["solver_latency_ms"];
    const auto& st = report["settle_latency_ms"];
    std::cout << fmt::format(
        "  solver latency: p50 {:.1f} ms, p95 {:.1f} ms ({} inputs); settle latency: p50 {:.0f} ms, p95 {:.0f} ms ({} settled)\n"
        "  solver: {:.0f} iterations per second while solving\n",
        sl["p50"].get<double>(), sl["p95"].get<double>(), sl["count"].get<int>(), st["p50"].get<double>(),
        st["p95"].get<double>(), st["count"].get<int>(), report["solver_iterations_per_second"].get<double>());
    if (!o->out.empty()) {
      std::ofstream out(o->out);
      out << report.dump(2) << '\n';
      if (!out) throw Error(fmt::format("{}: cannot write the report", o->out));
    }
    try {
      if (!o->csv.empty()) profiler.write_csv(o->csv);
      if (!o->trace.empty()) profiler.write_trace(o->trace);
      if (!o->plot.empty()) profiler.write_plot(o->plot);
    } catch (const std::exception& ex) {
      throw Error(ex.what());
    }
    if (!soak_folder.empty()) {
      std::filesystem::remove_all(soak_folder);
      if (!soak_verdict(profiler, soak_specs, o->open_every)) throw Error("the soak's memory or Vulkan objects grew");
    }
    if (code != 0) throw Error("the editor reported Vulkan validation messages");
  });
}

}  // namespace arap::cli

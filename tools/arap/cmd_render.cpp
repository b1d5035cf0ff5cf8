// `arap render MESH ...`: one frame offscreen (no window or display needed), to a PNG, and GPU picks.
#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <optional>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "arap/atomic_write.h"
#include "arap/constraints.h"
#include "arap/diagnostics.h"
#include "commands.h"
#include "arap/solver.h"
#include "engine/render/heat_map.h"
#include "engine/render/mesh_renderer.h"
#include "engine/render/offscreen.h"

namespace arap::cli {

namespace {

std::array<double, 2> parse_pair(const std::string& text, const char* what) {
  std::istringstream in(text);
  double x = 0, y = 0;
  char comma = 0;
  if (!(in >> x >> comma >> y) || comma != ',' || !(in >> std::ws).eof())
    throw CLI::ValidationError(what, fmt::format("{} '{}' must be X,Y", what, text));
  return {x, y};
}

}  // namespace

void add_raster_option(CLI::App& cmd, std::string& raster) {
  cmd.add_option("--raster", raster,
                 "compute (a visibility buffer rasterised by compute shaders), hardware (the graphics pipeline) or "
                 "auto: compute on a CPU device such as lavapipe, hardware on a GPU")
      ->check(CLI::IsMember({"compute", "hardware", "auto"}));
}

void add_up_option(CLI::App& cmd, std::string& up) {
  cmd.add_option("--up", up,
                 "The world axis that appears up and that orbits turn about: x, y or z, optionally signed (-z); with "
                 "+z the default view looks along +Y")
      ->check([](const std::string& text) {
        try {
          engine::parse_up_axis(text);
          return std::string();
        } catch (const std::invalid_argument& e) {
          return std::string(e.what());
        }
      });
}

engine::Camera camera_option(const std::string& text, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                             const std::string& up) {
  try {
    return engine::camera_for_box(text, {lo.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), hi.z()}, engine::parse_up_axis(up));
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError("--camera", e.what());
  }
}

engine::Camera camera_option(const std::string& text, const Mesh& mesh, const std::string& up) {
  const MeshStats s = compute_stats(mesh);
  return camera_option(text, s.bbox_min, s.bbox_max, up);
}

void add_render(CLI::App& app) {
  struct Options {
    std::string mesh, positions, constraints, camera, background = "255,255,255", out, raster = "auto", colour = "auto",
                up = "y";
    double colour_max = 0;
    std::vector<std::string> picks;
    int width = 800, height = 600, frames = 1;
    bool wireframe = false, validation = false, verbose = false;
  };
  auto opts = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("render", "Render a mesh offscreen to a PNG and pick pixels on the GPU");
  cmd->add_option("mesh", opts->mesh, "Mesh file (.obj, .off, .ply, .stl)")->required();
  cmd->add_option("--positions", opts->positions, "A mesh file with the same vertex count whose positions are drawn");
  cmd->add_option("--constraints", opts->constraints, "Constraints JSON: colours the fixed and handle vertices");
  cmd->add_option("--width", opts->width, "Image width")->check(CLI::Range(1, 16384));
  cmd->add_option("--height", opts->height, "Image height")->check(CLI::Range(1, 16384));
  cmd->add_option("--camera", opts->camera, "\"eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=DEG\", each key over the default view: the box from +Z "
                  "(from --up's front), or from an oblique view where the box is flat or thin that way");
  add_up_option(*cmd, opts->up);
  cmd->add_flag("--wireframe", opts->wireframe, "Draw the edges over the surface");
  cmd->add_option("--colour", opts->colour,
                  "state (one surface colour, and the fixed and handle colours), file (the mesh file's vertex colours, texture or face colours "
                  "under those, in that order where it has several), face (the face colours alone), texture (an OBJ's texture alone), auto (file where the file has colours, else state) or rigidity: each vertex's share of the ARAP "
                  "energy of the --positions pose per rest area, in viridis from 0 (rigid), with a legend")
      ->check(CLI::IsMember({"auto", "state", "file", "face", "texture", "rigidity"}));
  cmd->add_option("--colour-max", opts->colour_max, "The rigidity at the top of the colour scale (default: the 99th percentile)")
      ->check(finite_number(true));
  add_raster_option(*cmd, opts->raster);
  cmd->add_option("--background", opts->background, "R,G,B in 0..255 for every pixel no triangle covers");
  cmd->add_option("--out", opts->out, "Write the image (.png)");
  cmd->add_option("--frames", opts->frames,
                  "Draw N poses (deform --frames' output): --positions and --out each with a run of '#' for the frame's "
                  "number, one camera for them all (the default frames every pose), one rigidity scale")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--pick", opts->picks, "Pixel X,Y (top-left origin, centres at +0.5): prints the hit as JSON");
  cmd->add_flag("--validation", opts->validation, "Enable the Vulkan validation layers; any message fails the run");
  cmd->add_flag("--verbose", opts->verbose, "Print every Vulkan device found, which was chosen and why others were not");
  cmd->callback([opts] {
    if (opts->out.empty() && opts->picks.empty()) throw CLI::ValidationError("render", "nothing to do: give --out or --pick");
    int rgb[3];
    {
      std::istringstream in(opts->background);
      char c1 = 0, c2 = 0;
      if (!(in >> rgb[0] >> c1 >> rgb[1] >> c2 >> rgb[2]) || c1 != ',' || c2 != ',' || !(in >> std::ws).eof() ||
          std::min({rgb[0], rgb[1], rgb[2]}) < 0 || std::max({rgb[0], rgb[1], rgb[2]}) > 255)
        throw CLI::ValidationError("--background", fmt::format("'{}' must be R,G,B with each in 0..255", opts->background));
    }
    std::vector<std::array<double, 2>> picks;
    for (const std::string& p : opts->picks) picks.push_back(parse_pair(p, "--pick"));
    const int frames = opts->frames;
    if (frames > 1) {
      if (!opts->picks.empty()) throw CLI::ValidationError("--frames", "--pick picks in one frame: leave out --frames");
      for (const auto& [flag, path] : {std::pair{"--positions", opts->positions}, std::pair{"--out", opts->out}})
        if (frame_path(path, 1, frames) == path)
          throw CLI::ValidationError(flag, "with --frames, the name needs a run of '#' for the frame's number (pose-###.obj)");
    }
    // Frame k's files (1-based); one frame's are the names as given.
    const auto pose_path = [&](int k) { return frames > 1 ? frame_path(opts->positions, k, frames) : opts->positions; };
    const auto out_path = [&](int k) { return frames > 1 ? frame_path(opts->out, k, frames) : opts->out; };
    if (!opts->out.empty()) {
      engine::require_png_name(out_path(1));
      require_writable(out_path(1));
    }

    const LoadedMesh loaded = load_reporting(opts->mesh);
    const bool has_colours = loaded.colours.rows() > 0 || loaded.face_colours.rows() > 0 || loaded.texture != nullptr;
    if (opts->colour == "file" && !has_colours)
      throw CLI::ValidationError("--colour",
                                 fmt::format("{} has no vertex colours, face colours or texture: use --colour state", opts->mesh));
    if (opts->colour == "texture" && loaded.texture == nullptr)
      throw CLI::ValidationError("--colour", fmt::format("{} has no texture (an OBJ material's map_Kd): use --colour state", opts->mesh));
    if (opts->colour == "face" && loaded.face_colours.rows() == 0)
      throw CLI::ValidationError("--colour", fmt::format("{} has no face colours: use --colour state", opts->mesh));
    const bool file_colours = opts->colour == "file" || (opts->colour == "auto" && has_colours);
    Mesh mesh = loaded.mesh;
    const auto pose_of = [&](int k) { return load_pose_reporting(pose_path(k), mesh, opts->mesh); };
    if (!opts->positions.empty()) mesh.positions = pose_of(1);
    Constraints constraints;
    if (!opts->constraints.empty()) constraints = load_constraints(opts->constraints, loaded.mesh.positions);
    std::optional<Solver> rigidity_solver;
    if (opts->colour == "rigidity") rigidity_solver.emplace(loaded.mesh);
    const auto rigidity_of = [&](const Positions& pose) {
      rigidity_solver->set_pose(pose);
      rigidity_solver->refit_rotations();
      const Eigen::VectorXd rigidity = rigidity_solver->vertex_energies(true);
      return std::vector<double>(rigidity.begin(), rigidity.end());
    };

    // One camera and one colour scale for every frame: a first pass over the poses finds their box and the
    // largest of their 99th percentiles.
    const MeshStats first = compute_stats(mesh);
    Eigen::Vector3d lo = first.bbox_min, hi = first.bbox_max;
    // The first frame's rigidity is kept for its image; the others' are computed again as they are drawn, so
    // that no more than one pose is held at a time.
    std::vector<double> first_rigidity;
    if (rigidity_solver) first_rigidity = rigidity_of(mesh.positions);
    double scale = opts->colour_max;
    if (rigidity_solver && scale == 0) scale = engine::auto_scale(first_rigidity);
    for (int k = 2; k <= frames; ++k) {
      const Mesh posed{pose_of(k), mesh.triangles};
      const MeshStats s = compute_stats(posed);
      lo = lo.cwiseMin(s.bbox_min), hi = hi.cwiseMax(s.bbox_max);
      if (rigidity_solver && opts->colour_max == 0) scale = std::max(scale, engine::auto_scale(rigidity_of(posed.positions)));
    }
    const engine::Camera camera = camera_option(opts->camera, lo, hi, opts->up);

    engine::vk::ContextOptions context_options;
    context_options.validation = opts->validation || std::getenv("ARAP_VALIDATION") != nullptr;
    engine::vk::Context ctx(context_options);
    if (opts->verbose)
      for (const auto& d : ctx.device_reports())
        std::cerr << fmt::format("arap: device {} ({}): {}\n", d.name, d.type,
                                 d.chosen                     ? "chosen"
                                 : d.rejected_because.empty() ? "usable, ranked lower"
                                                              : d.rejected_because);
    engine::OffscreenTarget target(ctx, static_cast<uint32_t>(opts->width), static_cast<uint32_t>(opts->height));
    engine::MeshRenderer renderer(ctx, target.render_pass(), mesh);
    std::vector<uint32_t> state(static_cast<std::size_t>(mesh.vertex_count()), 0);
    for (int v : constraints.fixed) state[static_cast<std::size_t>(v)] = VERTEX_FIXED;
    for (const HandleTarget& h : constraints.handles) state[static_cast<std::size_t>(h.vertex)] = VERTEX_HANDLE;
    if (file_colours) engine::colour_vertices(loaded.colours, state);
    renderer.set_face_colours(loaded.face_colours);
    if (!renderer.set_texture(loaded.texture.get(), loaded.corner_uvs))
      std::cerr << fmt::format("arap: {}'s texture is larger than {} draws ({} a side): drawn without it\n", opts->mesh,
                               ctx.properties().deviceName, ctx.properties().limits.maxImageDimension2D);

    engine::DrawSettings draw;
    draw.raster = engine::choose_raster(opts->raster, ctx);
    draw.extent = target.extent();
    draw.look_through(camera, static_cast<double>(opts->width) / opts->height);
    draw.wireframe = opts->wireframe;
    draw.face_colours = file_colours || opts->colour == "face";
    draw.texture = file_colours || opts->colour == "texture";
    if (draw.face_colours && draw.raster == engine::Raster::hardware && loaded.face_colours.rows() > 0 && !ctx.fragment_primitive_id())
      std::cerr << fmt::format("arap: {} has no geometryShader feature (gl_PrimitiveID): the hardware raster draws no face "
                               "colours; use --raster compute\n", ctx.properties().deviceName);
    const std::array<float, 3> background = {rgb[0] / 255.0f, rgb[1] / 255.0f, rgb[2] / 255.0f};
    for (int k = 1; k <= frames; ++k) {
      const Positions pose = k == 1 ? mesh.positions : pose_of(k);
      renderer.set_positions(0, pose);
      std::vector<uint32_t> flags = state;
      if (rigidity_solver) {
        const std::vector<double> values = k == 1 ? first_rigidity : rigidity_of(pose);
        engine::colour_vertices(values, scale, flags);
        std::cerr << fmt::format("rigidity{}: max {:.4g}, 99th percentile {:.4g}, colour scale 0 .. {:.4g}\n",
                                 frames > 1 ? fmt::format(" of frame {}", k) : "", *std::max_element(values.begin(), values.end()),
                                 engine::auto_scale(values), scale);
      }
      std::copy(flags.begin(), flags.end(), renderer.flags(0));
      draw.positions_changed = true;
      target.render(engine::mesh_frame(renderer, draw), background);
      if (opts->out.empty()) continue;
      std::vector<uint8_t> pixels = target.pixels();
      if (rigidity_solver && scale > 0) engine::draw_legend(pixels, target.extent().width, target.extent().height, scale, "rigidity");
      engine::write_png(out_path(k), pixels, target.extent().width, target.extent().height);
      std::cerr << fmt::format("wrote {} ({}x{}, {})\n", out_path(k), opts->width, opts->height, ctx.properties().deviceName);
    }
    for (const auto& [x, y] : picks) {
      const engine::Ray ray = camera.ray(x, y, opts->width, opts->height);
      ctx.immediate_submit([&](VkCommandBuffer c) { renderer.record_pick(c, 0, ray); });
      const engine::PickResult r = renderer.pick_result(0);
      nlohmann::json j = {{"hit", r.hit}};
      if (r.hit) {
        j["triangle"] = r.triangle;
        j["vertex"] = r.vertex;
        j["barycentric"] = {r.barycentric.x, r.barycentric.y, r.barycentric.z};
        j["position"] = {r.position.x, r.position.y, r.position.z};
        j["depth"] = r.depth;
      }
      std::cout << j.dump() << '\n';
    }
    if (ctx.validation_errors() + ctx.validation_warnings() > 0)
      throw Error(fmt::format("{} Vulkan validation errors and {} warnings (printed above)", ctx.validation_errors(),
                              ctx.validation_warnings()));
  });
}

}  // namespace arap::cli

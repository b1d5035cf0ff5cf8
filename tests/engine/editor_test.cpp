// The editor driven by scripts under Xvfb with validation on: paint fixed and handle regions, drag,
// wait, export; the exported pose meets its constraints and has the energy `arap deform` reaches; undo
// and redo restore exact poses; a failed load keeps the state; the screenshot shows the mesh.
#include <gtest/gtest.h>
#include <stb_image.h>
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <set>
#include <tuple>

#include <fstream>
#include <nlohmann/json.hpp>

#include "arap/constraints.h"
#include "arap/diagnostics.h"
#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "engine/editor/editor.h"
#include "engine/editor/frame_pacing.h"
#include "engine/editor/recovery.h"
#include "pinhole.h"
#include "test_support.h"

namespace engine {
namespace {

constexpr int width = 800, height = 600;

// The editors these tests start autosave into this process's scratch folder, not the user's state folder
// (and not into one file that the tests CTest runs side by side would share).
const bool recovery_in_scratch = ::setenv("ARAP_RECOVERY", (arap::test::scratch_dir() / "recovery.json").c_str(), 1) == 0;

// The pixel where vertex v of the rest mesh appears with the editor's opening camera (the documented
// default camera, in the tests' own model).
Eigen::Vector2d pixel_of(const arap::Mesh& m, int v) {
  return test::Pinhole::default_for(m.positions, width, height).pixel(m.positions.row(v).transpose());
}

// The front-most vertex (largest z) among those whose y is within [lo, hi], nearest the x axis.
int front_vertex(const arap::Mesh& m, double lo, double hi) {
  int best = -1;
  for (int v = 0; v < m.vertex_count(); ++v)
    if (m.positions(v, 1) >= lo && m.positions(v, 1) <= hi && std::abs(m.positions(v, 0)) < 0.15 &&
        (best < 0 || m.positions(v, 2) > m.positions(best, 2)))
      best = v;
  return best;
}

using Events = nlohmann::json;
Events move(double x, double y) { return {{"type", "mouse_move"}, {"x", x}, {"y", y}}; }
Events key(const char* k) { return {{"type", "key"}, {"key", k}}; }
Events button(const char* type) { return {{"type", type}, {"button", "left"}}; }

// Runs `arap edit` on the bundled mesh `mesh` with the script; returns the exit code.
int run_editor(const std::vector<Events>& events, const std::string& name, const std::string& mesh = "cactus.obj",
               const std::string& extra = "--tolerance 1e-10 --iterations 20000") {
  const auto script = arap::test::write_file(name + ".json", nlohmann::json{{"events", events}}.dump(1));
  const auto log = arap::test::scratch_dir() / (name + ".log");
  const std::string command = std::string(ARAP_EXECUTABLE) + " edit '" + (arap::test::source_dir() / "assets" / mesh).string() +
                              "' " + extra + " --validation --width " + std::to_string(width) + " --height " +
                              std::to_string(height) + " --script '" + script.string() + "' > '" + log.string() + "' 2>&1";
  const int status = std::system(command.c_str());
  std::cerr << arap::test::read_file(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// What the last run_editor(..., name) printed.
std::string editor_output(const std::string& name) { return arap::test::read_file(arap::test::scratch_dir() / (name + ".log")); }

// Paint the bottom fixed and the top as a handle, then drag the handle 120 pixels right.
struct Aim {
  double bottom_lo, bottom_hi, top_lo, top_hi;  // y ranges of the regions to paint
};
constexpr Aim cactus_aim{-0.3, -0.1, 2.45, 2.6};

std::vector<Events> paint_and_drag(const arap::Mesh& m, const std::string& dir, const Aim& aim = cactus_aim) {
  // Aimed exactly at vertices (the bar's lie on grid lines): the watertight pick hits them.
  const Eigen::Vector2d bottom = pixel_of(m, front_vertex(m, aim.bottom_lo, aim.bottom_hi));
  const Eigen::Vector2d top = pixel_of(m, front_vertex(m, aim.top_lo, aim.top_hi));
  std::vector<Events> e = {move(bottom.x(), bottom.y()), key("1"), button("mouse_down")};
  for (int k = -3; k <= 3; ++k) e.push_back(move(bottom.x() + 8 * k, bottom.y()));
  e.push_back(button("mouse_up"));
  e.insert(e.end(),
           {move(top.x(), top.y()), key("2"), button("mouse_down"), move(top.x() + 5, top.y()), button("mouse_up"), key("0")});
  e.push_back({{"type", "wait_solver"}});
  e.push_back({{"type", "export"}, {"path", dir + "/before.obj"}});
  e.insert(e.end(), {move(top.x(), top.y()), button("mouse_down")});
  for (int k = 1; k <= 12; ++k) e.push_back(move(top.x() + 10 * k, top.y()));
  e.push_back(button("mouse_up"));
  e.push_back({{"type", "wait_solver"}});
  e.push_back({{"type", "export"}, {"path", dir + "/after.obj"}});
  e.push_back({{"type", "save_constraints"}, {"path", dir + "/constraints.json"}});
  return e;
}

struct DragCase {
  const char* mesh;
  Aim aim;
  const char* raster;  // the picks read what this raster drew
  friend std::ostream& operator<<(std::ostream& os, const DragCase& c) { return os << c.mesh << " " << c.raster; }
};

class PaintAndDrag : public ::testing::TestWithParam<DragCase> {};

TEST_P(PaintAndDrag, ExportMatchesDeform) {
  const DragCase param = GetParam();
  const auto mesh_path = arap::test::source_dir() / "assets" / param.mesh;
  const arap::Mesh m = arap::load_mesh(mesh_path).mesh;
  const std::string dir = (arap::test::scratch_dir() / (std::string(param.mesh) + "-" + param.raster)).string();
  std::filesystem::create_directories(dir);
  std::vector<Events> events = paint_and_drag(m, dir, param.aim);
  events.push_back({{"type", "screenshot"}, {"path", dir + "/shot.png"}});
  events.push_back({{"type", "quit"}});
  ASSERT_EQ(run_editor(events, std::string("drag-") + param.mesh + "-" + param.raster, param.mesh,
                       std::string("--tolerance 1e-10 --iterations 20000 --raster ") + param.raster),
            0);

  const arap::Constraints c = arap::load_constraints(dir + "/constraints.json", m.positions);
  ASSERT_GT(c.fixed.size(), 5u);
  ASSERT_GT(c.handles.size(), 0u);
  const arap::Mesh after = arap::load_mesh(dir + "/after.obj").mesh;
  for (int v : c.fixed) EXPECT_EQ(after.positions.row(v), m.positions.row(v)) << "fixed vertex " << v << " moved";
  // The drag went 120 pixels right from the top vertex: the handle moved that many pixels' world size at
  // the vertex's depth, along the camera's right.
  const test::Pinhole camera = test::Pinhole::default_for(m.positions, width, height);
  const int top = front_vertex(m, param.aim.top_lo, param.aim.top_hi);
  const Eigen::Vector3d drag = 120 * camera.pixel_size(camera.depth(m.positions.row(top).transpose())) * camera.right;
  for (const auto& h : c.handles) {
    EXPECT_LT((after.positions.row(h.vertex).transpose() - h.position).norm(), 1e-9) << "handle " << h.vertex;
    const Eigen::Vector3d moved = h.position - m.positions.row(h.vertex).transpose();
    EXPECT_LT((moved - drag).norm(), 0.1 * drag.norm()) << "handle " << h.vertex << " moved " << moved.transpose();
  }
  // The pose's energy is what `arap deform` reaches with the saved constraints.
  const auto report = std::filesystem::path(dir) / "deform.json";
  const std::string deform = std::string(ARAP_EXECUTABLE) + " deform '" + mesh_path.string() + "' --constraints '" + dir +
                             "/constraints.json' --tolerance 1e-10 --iterations 20000 --report '" + report.string() +
                             "' > /dev/null";
  ASSERT_EQ(std::system(deform.c_str()), 0);
  const double expected = nlohmann::json::parse(arap::test::read_file(report))["energy"].back().get<double>();
  arap::Solver solver(m);
  const double energy = solver.energy_of(after.positions);
  EXPECT_NEAR(energy, expected, 1e-4 * expected);

  int w = 0, h = 0, ch = 0;
  unsigned char* shot = stbi_load((dir + "/shot.png").c_str(), &w, &h, &ch, 4);
  ASSERT_NE(shot, nullptr);
  EXPECT_EQ(w, width);
  EXPECT_EQ(h, height);
  // The mesh is drawn: light grey pixels right of the panel, on the dark background.
  std::size_t light = 0, area = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 420; x < w; ++x, ++area) {
      const unsigned char* p = shot + 4 * (y * w + x);
      light += p[0] + p[1] + p[2] > 3 * 120;
    }
  EXPECT_GT(light, area / 50) << "the screenshot shows the mesh";
  // The background exactly (0.16, 0.17, 0.20), in R, G, B order.
  const unsigned char* corner = shot + 4 * ((h - 1) * w + (w - 1));
  EXPECT_EQ(corner[0], 41);
  EXPECT_EQ(corner[1], 43);
  EXPECT_EQ(corner[2], 51);
  stbi_image_free(shot);
}

INSTANTIATE_TEST_SUITE_P(Meshes, PaintAndDrag,
                         ::testing::Values(DragCase{"cactus.obj", cactus_aim, "compute"},
                                           DragCase{"cactus.obj", cactus_aim, "hardware"},
                                           DragCase{"bar.obj", {0.1, 0.2, 3.8, 3.9}, "compute"},
                                           DragCase{"bar.obj", {0.1, 0.2, 3.8, 3.9}, "hardware"}),
                         [](const auto& info) { return std::string(info.param.mesh).substr(0, 3) + "_" + info.param.raster; });

// `arap edit`'s options for solves held to a cap of iterations (--tolerance 0) that takes the release build
// about a second per 10,000; under the sanitizers (tools/sanitize) an iteration costs some three (ASan) or
// twenty (TSan) times more, and the cap shrinks to match.
std::string held_solves(int iterations) {
  const char* sanitized = std::getenv("ARAP_SANITIZED");
  const int slowdown = sanitized == nullptr ? 1 : std::string(sanitized) == "thread" ? 20 : 3;
  return "--tolerance 0 --iterations " + std::to_string(iterations / slowdown);
}

// The frames drawn, from the exit summary ("arap edit: N frames (and K paced while settling or idle) on
// ..."): N + K, since whether a frame after the input is paced depends on the machine's load.
int frames_drawn(const std::string& output) {
  const auto at = output.find("arap edit: ");
  int frames = 0, paced = 0;
  if (at == std::string::npos || std::sscanf(output.c_str() + at, "arap edit: %d frames (and %d paced", &frames, &paced) < 1)
    return -1;
  return frames + paced;
}

TEST(Editor, WaitSettledDrawsOnUntilTheSolverSettles) {
  // The same paint and drag twice: wait_solver blocks the frame loop until the solver is idle, wait_settled
  // holds only the script. Both exports are the settled pose; only the second run draws frames meanwhile
  // (each of its two waits starts with a request in flight that takes several frames, so at least one frame
  // each: a solve that converges at once can end before the wait first looks, on a loaded machine).
  const auto mesh_path = arap::test::source_dir() / "assets/cactus.obj";
  const arap::Mesh m = arap::load_mesh(mesh_path).mesh;
  std::vector<int> frames;
  std::vector<double> energies;
  for (const char* wait : {"wait_solver", "wait_settled"}) {
    SCOPED_TRACE(wait);
    const std::string dir = (arap::test::scratch_dir() / wait).string();
    std::filesystem::create_directories(dir);
    std::vector<Events> events = paint_and_drag(m, dir);
    for (Events& e : events)
      if (e["type"] == "wait_solver") e["type"] = wait;
    events.push_back({{"type", "quit"}});
    ASSERT_EQ(run_editor(events, std::string("waits-") + wait, "cactus.obj", held_solves(3000)), 0);
    frames.push_back(frames_drawn(editor_output(std::string("waits-") + wait)));
    arap::Solver solver(m);
    energies.push_back(solver.energy_of(arap::load_mesh(dir + "/after.obj").mesh.positions));
  }
  EXPECT_GT(frames[0], 0);
  EXPECT_GE(frames[1], frames[0] + 2);
  EXPECT_GT(energies[0], 0.0);
  EXPECT_NEAR(energies[1], energies[0], 1e-4 * energies[0]);
}

TEST(Editor, AWindowPacesItsFramesWhileTheSolverSettles) {
  // The same paint and drag, the second wait a wait_settled over a solve held to its cap of iterations (a
  // second or two): once the drag's input is over, the window draws paced frames (frame_pacing.h), which
  // the exit summary counts, and the settled pose is still the one exported.
  const auto mesh_path = arap::test::source_dir() / "assets/cactus.obj";
  const arap::Mesh m = arap::load_mesh(mesh_path).mesh;
  const std::string dir = (arap::test::scratch_dir() / "paced").string();
  std::filesystem::create_directories(dir);
  std::vector<Events> events = paint_and_drag(m, dir);
  events[std::find(events.rbegin(), events.rend(), Events{{"type", "wait_solver"}}).base() - events.begin() - 1] = {
      {"type", "wait_settled"}};
  events.push_back({{"type", "quit"}});
  const auto start = std::chrono::steady_clock::now();
  ASSERT_EQ(run_editor(events, "paced", "cactus.obj", held_solves(6000)), 0);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string out = editor_output("paced");
  const auto at = out.find(" paced while settling");
  ASSERT_NE(at, std::string::npos) << out;
  const auto open = out.rfind("(and ", at);
  const int paced = std::stoi(out.substr(open + 5, at - open - 5));
  EXPECT_GE(paced, 3);
  EXPECT_LE(paced, seconds / settle_frame_min_s + 1);
  const arap::Mesh after = arap::load_mesh(dir + "/after.obj").mesh;
  arap::Solver solver(m);
  EXPECT_GT(solver.energy_of(after.positions), 0.0);
}

TEST(Editor, ADenseMeshOffersSmoothRotationsAndThePanelsButtonsTakeTheAnswer) {
  // A grid of 317 x 317 vertices, past dense_mesh_vertices. A script's press clicks the panel's button of that
  // label; pressing one the panel does not show fails the script (exit 1), naming it.
  const arap::Mesh grid = arap::make_grid(316);
  ASSERT_GE(grid.vertex_count(), dense_mesh_vertices);
  const std::string dense = (arap::test::scratch_dir() / "dense-grid.off").string();
  arap::save_mesh(dense, grid);
  const Events use = {{"type", "press"}, {"label", "use smooth rotations"}};
  const Events keep = {{"type", "press"}, {"label", "keep plain ARAP"}};
  const Events wait = {{"type", "wait_solver"}}, quit = {{"type", "quit"}};
  ASSERT_EQ(run_editor({use, wait, quit}, "dense-use", dense), 0);
  EXPECT_NE(editor_output("dense-use").find("energy smooth-rotations"), std::string::npos) << "the solver switched";
  ASSERT_EQ(run_editor({keep, wait, quit}, "dense-keep", dense), 0);
  EXPECT_NE(editor_output("dense-keep").find("energy spokes-and-rims"), std::string::npos) << "plain ARAP kept";
  for (const auto& [name, mesh, events] :
       {std::tuple<std::string, std::string, std::vector<Events>>{"dense-kept-then-use", dense, {keep, wait, use, quit}},
        {"dense-used-then-use", dense, {use, wait, use, quit}},
        {"small-use", "cactus.obj", {use, quit}}}) {
    SCOPED_TRACE(name);
    EXPECT_EQ(run_editor(events, name, mesh), 1) << "the offer is not on the panel";
    EXPECT_NE(editor_output(name).find("no button 'use smooth rotations'"), std::string::npos);
  }
}

// A constraint file's rigid group and a second group (numbered 4) open as two handle groups; the panel's
// "turn" turns the current one, group 0, a quarter about y through its centre; "save constraints" writes the
// groups back, renumbered, with the turned targets, and the pose meets them.
TEST(Editor, AFilesGroupsOpenAsHandleGroupsAndThePanelTurnsOne) {
  const arap::Mesh bar = arap::load_mesh(arap::test::source_dir() / "assets/bar.obj").mesh;
  nlohmann::json fixed = nlohmann::json::array(), top = nlohmann::json::array(), ring = nlohmann::json::array();
  for (int v = 0; v < bar.vertex_count(); ++v) {
    if (bar.positions(v, 1) < 0.01) fixed.push_back(v);
    if (bar.positions(v, 1) > 3.99) top.push_back(v);
    if (std::abs(bar.positions(v, 1) - 2) < 0.05) ring.push_back(v);
  }
  const nlohmann::json doc = {{"fixed", fixed},
                              {"handles", {{{"vertices", top}, {"translate", {0.5, 0, 0}}}, {{"vertices", ring}, {"group", 4}}}}};
  const auto file = arap::test::write_file("bar-groups.json", doc.dump());
  const std::string dir = (arap::test::scratch_dir() / "turned").string();
  std::filesystem::create_directories(dir);
  const std::vector<Events> events = {{{"type", "press"}, {"label", "turn"}},
                                      {{"type", "wait_solver"}},
                                      {{"type", "save_constraints"}, {"path", dir + "/saved.json"}},
                                      {{"type", "export"}, {"path", dir + "/turned.obj"}},
                                      {{"type", "quit"}}};
  ASSERT_EQ(run_editor(events, "turn-group", "bar.obj", "--constraints '" + file.string() + "' --tolerance 1e-10 --iterations 20000"), 0);
  const arap::Constraints saved = arap::load_constraints(dir + "/saved.json", bar.positions);
  const arap::Positions pose = arap::load_mesh(dir + "/turned.obj").mesh.positions;
  ASSERT_EQ(saved.handles.size(), top.size() + ring.size());
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& v : top) centre += bar.positions.row(v.get<int>()).transpose() / static_cast<double>(top.size());
  centre.x() += 0.5;
  for (const auto& h : saved.handles) {
    const bool on_top = bar.positions(h.vertex, 1) > 3.99;
    EXPECT_EQ(h.group, on_top ? 0 : 1) << "vertex " << h.vertex;
    Eigen::Vector3d expected = bar.positions.row(h.vertex).transpose();
    if (on_top) {
      const Eigen::Vector3d d = expected + Eigen::Vector3d(0.5, 0, 0) - centre;
      expected = centre + Eigen::Vector3d(d.z(), d.y(), -d.x());
    }
    EXPECT_LT((h.position - expected).norm(), 1e-12) << "vertex " << h.vertex;
    EXPECT_LT((pose.row(h.vertex).transpose() - h.position).norm(), 1e-9) << "vertex " << h.vertex;
  }
}

TEST(Editor, ThePanelsUpAxisShowsAZUpMeshUprightAndOpeningAnotherKeepsIt) {
  // The cactus turned to stand along +Z, (x, y, z) -> (x, -z, y). With +Z up (the panel's "+z") the editor
  // shows it as it shows the cactus itself, so the same script paints the same vertices and drags the top
  // the same way: the saved targets and the pose are the untouched cactus' turned. The file is opened again
  // after the press, and keeps the axis.
  const arap::Mesh cactus = arap::load_mesh(arap::test::source_dir() / "assets/cactus.obj").mesh;
  const auto [turned, turned_path] = arap::test::cactus_standing_on_z("cactus-standing-on-z.obj");
  const auto run_in = [&](const std::string& name, std::vector<Events> first, const std::string& mesh) {
    const std::string dir = (arap::test::scratch_dir() / name).string();
    std::filesystem::create_directories(dir);
    const std::vector<Events> drag = paint_and_drag(cactus, dir);
    first.insert(first.end(), drag.begin(), drag.end());
    first.push_back({{"type", "quit"}});
    EXPECT_EQ(run_editor(first, name, mesh), 0);
    return dir;
  };
  const std::string upright = run_in("up-y", {}, "cactus.obj");
  // (The screenshot holds the script until a frame has drawn the new view, which the picks read.)
  const auto shot = arap::test::scratch_dir() / "z-up.png";
  const std::string z_up = run_in("up-z",
                                  {{{"type", "press"}, {"label", "+z"}},
                                   {{"type", "open"}, {"path", turned_path.string()}},
                                   {{"type", "screenshot"}, {"path", shot.string()}}},
                                  turned_path.string());
  const arap::Constraints a = arap::load_constraints(upright + "/constraints.json", cactus.positions);
  const arap::Constraints b = arap::load_constraints(z_up + "/constraints.json", turned.positions);
  ASSERT_GT(a.fixed.size(), 5u);
  ASSERT_GT(a.handles.size(), 0u);
  EXPECT_EQ(b.fixed, a.fixed);
  ASSERT_EQ(b.handles.size(), a.handles.size());
  for (std::size_t k = 0; k < a.handles.size(); ++k) {
    const Eigen::Vector3d p = a.handles[k].position;
    EXPECT_EQ(b.handles[k].vertex, a.handles[k].vertex);
    EXPECT_LT((b.handles[k].position - Eigen::Vector3d(p.x(), -p.z(), p.y())).norm(), 1e-5) << "handle " << a.handles[k].vertex;
  }
  const arap::Positions pa = arap::load_mesh(upright + "/after.obj").mesh.positions;
  const arap::Positions pb = arap::load_mesh(z_up + "/after.obj").mesh.positions;
  EXPECT_GT((pa - cactus.positions).cwiseAbs().maxCoeff(), 0.1) << "the drag moved the top";
  double apart = 0;
  for (int v = 0; v < cactus.vertex_count(); ++v)
    apart = std::max(apart, (pb.row(v).transpose() - Eigen::Vector3d(pa(v, 0), -pa(v, 2), pa(v, 1))).norm());
  EXPECT_LT(apart, 1e-4);
}

TEST(Editor, ACtrlDragBoxFixesTheBaseInViewOrThroughTheMeshAndIsDrawn) {
  const arap::Mesh m = arap::load_mesh(arap::test::source_dir() / "assets/cactus.obj").mesh;
  const test::Pinhole cam = test::Pinhole::default_for(m.positions, width, height);
  // Pressed at the right, clear of the panel, and dragged left over it.
  const Eigen::Vector2d a = cam.pixel({1.0, -0.6, 0.3}), b = cam.pixel({-1.0, 0.2, 0.3});
  ASSERT_GT(a.x(), 420);
  const std::string dir = (arap::test::scratch_dir() / "box").string();
  std::filesystem::create_directories(dir);
  const auto boxed = [&](const std::string& name) {
    return std::vector<Events>{move(a.x(), a.y()), {{"type", "mouse_down"}, {"button", "left"}, {"mods", {"ctrl"}}},
                               move(b.x(), b.y()), {{"type", "screenshot"}, {"path", dir + "/" + name + ".png"}},
                               // (Again: while the screenshot's frames pass, the window's own cursor events
                               // may bring back an older position.)
                               move(b.x(), b.y()), button("mouse_up"),
                               {{"type", "save_constraints"}, {"path", dir + "/" + name + ".json"}}};
  };
  std::vector<Events> events = {key("1")};
  for (const Events& e : boxed("in-view")) events.push_back(e);
  events.push_back({{"type", "key"}, {"key", "Z"}, {"mods", {"ctrl"}}});
  events.push_back({{"type", "press"}, {"label", "box through the mesh"}});
  events.push_back(key("Tab"));  // the box is drawn with the panel hidden too (its screenshot is checked below)
  for (const Events& e : boxed("through")) events.push_back(e);
  events.push_back(key("Tab"));
  // Then the panel's "grow (+)" and the "-" key: a ring more, and one less.
  events.push_back({{"type", "press"}, {"label", "grow (+)"}});
  events.push_back({{"type", "save_constraints"}, {"path", dir + "/grown.json"}});
  events.push_back(key("-"));
  events.push_back({{"type", "save_constraints"}, {"path", dir + "/shrunk.json"}});
  events.push_back({{"type", "press"}, {"label", "fill"}});
  events.push_back({{"type", "save_constraints"}, {"path", dir + "/filled.json"}});
  events.push_back({{"type", "quit"}});
  ASSERT_EQ(run_editor(events, "box"), 0);
  const auto fixed_in = [&](const std::string& name) {
    const arap::Constraints c = arap::load_constraints(dir + "/" + name + ".json", m.positions);
    return std::set<int>(c.fixed.begin(), c.fixed.end());
  };
  const std::set<int> in_view = fixed_in("in-view"), through = fixed_in("through");
  const std::set<int> grown = fixed_in("grown"), shrunk = fixed_in("shrunk");
  std::set<int> ring = through;
  for (int f = 0; f < m.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k)
      if (through.count(m.triangles(f, k))) ring.insert({m.triangles(f, 0), m.triangles(f, 1), m.triangles(f, 2)});
  EXPECT_EQ(grown, ring) << "the box's region and every vertex sharing a triangle with it";
  EXPECT_GT(grown.size(), through.size());
  EXPECT_TRUE(std::includes(shrunk.begin(), shrunk.end(), through.begin(), through.end()));
  EXPECT_LT(shrunk.size(), grown.size());
  EXPECT_EQ(fixed_in("filled").size(), static_cast<std::size_t>(m.vertex_count())) << "the cactus is one part";
  const Eigen::Vector2d lo = a.cwiseMin(b), hi = a.cwiseMax(b);
  std::set<int> sure, maybe;
  for (int v = 0; v < m.vertex_count(); ++v) {
    const Eigen::Vector2d px = cam.pixel(m.positions.row(v).transpose());
    // Within a pixel of an edge either way: the window's cursor reports whole pixels.
    if (((px - lo).array() > 1.0).all() && ((hi - px).array() > 1.0).all()) sure.insert(v);
    if (((px - lo).array() >= -1.0).all() && ((hi - px).array() >= -1.0).all()) maybe.insert(v);
  }
  EXPECT_GT(sure.size(), 30u);
  EXPECT_TRUE(std::includes(through.begin(), through.end(), sure.begin(), sure.end()));
  EXPECT_TRUE(std::includes(maybe.begin(), maybe.end(), through.begin(), through.end()));
  EXPECT_TRUE(std::includes(through.begin(), through.end(), in_view.begin(), in_view.end()));
  const double back = m.positions.col(2).minCoeff();
  const auto at_back = [&](int v) { return m.positions(v, 2) < back + 0.05; };
  EXPECT_TRUE(std::any_of(through.begin(), through.end(), at_back)) << "through to the back";
  EXPECT_TRUE(std::none_of(in_view.begin(), in_view.end(), at_back)) << "the back is not in view";
  EXPECT_GT(in_view.size(), 10u);
  // The box is drawn while it is dragged: its right edge, off the mesh, is light on the dark background.
  int w = 0, h = 0, ch = 0;
  unsigned char* shot = stbi_load((dir + "/through.png").c_str(), &w, &h, &ch, 3);
  ASSERT_NE(shot, nullptr);
  const int x = static_cast<int>(std::lround(hi.x())), y = static_cast<int>(0.5 * (lo.y() + hi.y()));
  int brightest = 0;
  for (int dx = -1; dx <= 1; ++dx) brightest = std::max<int>(brightest, shot[3 * (y * w + x + dx)]);
  EXPECT_GT(brightest, 150) << "the box's edge at " << x << ", " << y;
  EXPECT_EQ(shot[3 * (y * w + x + 6)], 41) << "the background right of it";
  stbi_image_free(shot);
}

// L, then ctrl + drag: a "C" round the trunk's base, pressed at the right clear of the panel, whose notch
// from the right keeps the vertices in it free; the outline is drawn while it is dragged.
TEST(Editor, ALassoFixesTheVerticesInsideItsOutlineAndIsDrawn) {
  const arap::Mesh m = arap::load_mesh(arap::test::source_dir() / "assets/cactus.obj").mesh;
  const test::Pinhole cam = test::Pinhole::default_for(m.positions, width, height);
  std::vector<Eigen::Vector2d> outline;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{
           {1.0, -0.7}, {1.0, 0.0}, {0.0, 0.0}, {0.0, 0.5}, {1.0, 0.5}, {1.0, 1.2}, {-1.0, 1.2}, {-1.0, -0.7}})
    outline.push_back(cam.pixel({x, y, 0.3}));
  ASSERT_GT(outline[0].x(), 560);
  const std::string dir = (arap::test::scratch_dir() / "lasso").string();
  std::filesystem::create_directories(dir);
  std::vector<Events> events = {key("L"), key("1"), {{"type", "press"}, {"label", "box through the mesh"}},
                                move(outline[0].x(), outline[0].y()), {{"type", "mouse_down"}, {"button", "left"}, {"mods", {"ctrl"}}}};
  for (std::size_t k = 1; k <= outline.size(); ++k)
    for (int step = 1; step <= 8; ++step) {
      const Eigen::Vector2d p = outline[k - 1] + (outline[k % outline.size()] - outline[k - 1]) * (step / 8.0);
      events.push_back(move(p.x(), p.y()));
    }
  events.push_back({{"type", "screenshot"}, {"path", dir + "/drawn.png"}});
  events.push_back(button("mouse_up"));
  events.push_back({{"type", "save_constraints"}, {"path", dir + "/lasso.json"}});
  events.push_back({{"type", "quit"}});
  ASSERT_EQ(run_editor(events, "lasso"), 0);
  const arap::Constraints c = arap::load_constraints(dir + "/lasso.json", m.positions);
  const std::set<int> got(c.fixed.begin(), c.fixed.end());
  // The test's reference: the winding number about the outline, a pixel's margin either way.
  const auto winding = [&](const Eigen::Vector2d& p) {
    double turn = 0;
    for (std::size_t k = 0; k < outline.size(); ++k) {
      const Eigen::Vector2d a = outline[k] - p, b = outline[(k + 1) % outline.size()] - p;
      turn += std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    }
    return std::lround(turn / (2 * EIGEN_PI)) != 0;
  };
  const auto edge_distance = [&](const Eigen::Vector2d& p) {
    double best = 1e300;
    for (std::size_t k = 0; k < outline.size(); ++k) {
      const Eigen::Vector2d a = outline[k], d = outline[(k + 1) % outline.size()] - a;
      best = std::min(best, (a + std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0) * d - p).norm());
    }
    return best;
  };
  int sure = 0, notch = 0;
  for (int v = 0; v < m.vertex_count(); ++v) {
    const Eigen::Vector2d px = cam.pixel(m.positions.row(v).transpose());
    if (edge_distance(px) < 1.0) continue;
    EXPECT_EQ(got.count(v) == 1, winding(px)) << "vertex " << v;
    sure += winding(px);
    if (m.positions(v, 0) > 0.1 && m.positions(v, 1) > 0.1 && m.positions(v, 1) < 0.4) ++notch;
  }
  EXPECT_GT(sure, 100);
  EXPECT_GT(notch, 5) << "vertices in the notch, left free";
  // The outline's first edge (the right side, below the notch), off the mesh, is light on the dark background.
  int w = 0, h = 0, ch = 0;
  unsigned char* shot = stbi_load((dir + "/drawn.png").c_str(), &w, &h, &ch, 3);
  ASSERT_NE(shot, nullptr);
  const int x = static_cast<int>(std::lround(outline[0].x())), y = static_cast<int>(0.5 * (outline[0].y() + outline[1].y()));
  int brightest = 0;
  for (int dx = -1; dx <= 1; ++dx) brightest = std::max<int>(brightest, shot[3 * (y * w + x + dx)]);
  EXPECT_GT(brightest, 150) << "the outline at " << x << ", " << y;
  stbi_image_free(shot);
}

TEST(Editor, UndoAndRedoRestoreExactPoses) {
  const arap::Mesh m = arap::load_mesh(arap::test::source_dir() / "assets/cactus.obj").mesh;
  const std::string dir = (arap::test::scratch_dir() / "undo").string();
  std::filesystem::create_directories(dir);
  std::vector<Events> events = paint_and_drag(m, dir);
  events.insert(events.end(), {{{"type", "key"}, {"key", "Z"}, {"mods", {"ctrl"}}},
                               {{"type", "wait_solver"}},
                               {{"type", "export"}, {"path", dir + "/undone.obj"}},
                               {{"type", "key"}, {"key", "Y"}, {"mods", {"ctrl"}}},
                               {{"type", "wait_solver"}},
                               {{"type", "export"}, {"path", dir + "/redone.obj"}},
                               {{"type", "quit"}}});
  ASSERT_EQ(run_editor(events, "undo"), 0);
  const arap::Positions before = arap::load_mesh(dir + "/before.obj").mesh.positions;
  const arap::Positions after = arap::load_mesh(dir + "/after.obj").mesh.positions;
  const arap::Positions undone = arap::load_mesh(dir + "/undone.obj").mesh.positions;
  const arap::Positions redone = arap::load_mesh(dir + "/redone.obj").mesh.positions;
  EXPECT_GT((after - before).cwiseAbs().maxCoeff(), 0.1);
  EXPECT_TRUE((undone.array() == before.array()).all()) << "undo restores the pose before the drag exactly";
  EXPECT_TRUE((redone.array() == after.array()).all()) << "redo restores the dragged pose exactly";
}

TEST(Editor, AFailedLoadKeepsTheMeshAndTheEdits) {
  const arap::Mesh m = arap::load_mesh(arap::test::source_dir() / "assets/cactus.obj").mesh;
  const std::string dir = (arap::test::scratch_dir() / "failed").string();
  std::filesystem::create_directories(dir);
  const auto truncated = arap::test::write_file("truncated.off", "OFF\n3 1 0\n0 0 0\n");
  const auto bad = arap::test::write_file("bad-range.json", R"({"fixed": [99999]})");
  // Then a mesh that opens: its export in its own format is its file with the vertices moved (here, at rest,
  // not at all), texture coordinates, material, group and quad kept, the material library relinked.
  const std::string square = "# a textured square\nmtllib paper.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0.5\nv 0 1 0\nvt 0 0\nvt 1 0\n"
                             "vt 1 1\nvt 0 1\ng sheet\nusemtl paper\nf 1/1 2/2 3/3 4/4\n";
  const auto textured = arap::test::write_file("square.obj", square);
  std::vector<Events> events = paint_and_drag(m, dir);
  events.insert(events.end(), {{{"type", "open"}, {"path", truncated.string()}},
                               {{"type", "open"}, {"path", dir + "/missing.obj"}},
                               {{"type", "load_constraints"}, {"path", bad.string()}},
                               {{"type", "wait_solver"}},
                               {{"type", "export"}, {"path", dir + "/kept.obj"}},
                               {{"type", "save_constraints"}, {"path", dir + "/kept.json"}},
                               {{"type", "open"}, {"path", textured.string()}},
                               {{"type", "wait_solver"}},
                               {{"type", "export"}, {"path", dir + "/square.obj"}},
                               {{"type", "quit"}}});
  ASSERT_EQ(run_editor(events, "failed"), 0);
  const arap::Positions after = arap::load_mesh(dir + "/after.obj").mesh.positions;
  const arap::Positions kept = arap::load_mesh(dir + "/kept.obj").mesh.positions;
  EXPECT_TRUE((kept.array() == after.array()).all()) << "the pose survived the failed loads";
  EXPECT_EQ(arap::test::read_file(dir + "/kept.json"), arap::test::read_file(dir + "/constraints.json"));
  std::string expected = square;  // written one folder down: its material library is one folder up
  expected.replace(expected.find("mtllib paper.mtl"), 16, "mtllib ../paper.mtl");
  EXPECT_EQ(arap::test::read_file(dir + "/square.obj"), expected);
}

TEST(Editor, AScriptEventThatFailsShutsDownCleanly) {
  // An export into a missing folder throws out of the frame loop: the editor reports it and exits 1, and
  // everything (ImGui's backends, the renderer, the device) is still torn down: no validation message.
  const std::vector<Events> events = {{{"type", "export"}, {"path", "/nonexistent/folder/pose.obj"}}, {{"type", "quit"}}};
  EXPECT_EQ(run_editor(events, "throws"), 1);
  const std::string out = editor_output("throws");
  EXPECT_NE(out.find("/nonexistent/folder/pose.obj"), std::string::npos) << out;
  EXPECT_EQ(out.find("vulkan"), std::string::npos) << out;
  // A screenshot under a mesh's name (the path field's last mesh) is refused, and the file stays.
  const auto mesh = arap::test::write_file("shot-target.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  EXPECT_EQ(run_editor({{{"type", "screenshot"}, {"path", mesh.string()}}, {{"type", "quit"}}}, "shot"), 1);
  EXPECT_NE(editor_output("shot").find(mesh.string() + ": a screenshot is a PNG"), std::string::npos) << editor_output("shot");
  EXPECT_EQ(arap::test::read_file(mesh), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
}

// The editor autosaves while the session changes; killed mid-session (SIGKILL: no clean exit), it leaves
// the recovery file, and `arap edit --restore` brings back the mesh, the constraints and the exact pose,
// then removes the file at its normal exit.
TEST(Editor, AKilledSessionIsRestoredFromTheRecoveryFile) {
  // The cactus standing on Z, edited with --up z: the same script paints and drags it as it does the cactus
  // (Editor.ThePanelsUpAxisShowsAZUpMeshUprightAndOpeningAnotherKeepsIt), and the restore must bring the
  // up axis back, not only the pose.
  const arap::Mesh cactus = arap::load_mesh(arap::test::source_dir() / "assets/cactus.obj").mesh;
  const auto [m, mesh_path] = arap::test::cactus_standing_on_z("killed-cactus-on-z.obj");
  const auto dir = arap::test::scratch_dir() / "killed";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string recovery = (dir / "recovery.json").string();
  // Paint and drag as the other tests do, then stay open (the quit is a day of frames away).
  std::vector<Events> events = paint_and_drag(cactus, dir.string());
  events.push_back({{"frame", 5'000'000}, {"type", "quit"}});
  const auto script = arap::test::write_file("killed.json", nlohmann::json{{"events", events}}.dump(1));
  const auto log = dir / "first.log";
  const std::string first = std::string(ARAP_EXECUTABLE) + " edit '" + mesh_path.string() +
                            "' --up z --tolerance 1e-10 --width 800 --height 600 --recovery '" + recovery + "' --script '" +
                            script.string() + "' > '" + log.string() + "' 2>&1 & echo $! > '" + (dir / "pid").string() + "'";
  ASSERT_EQ(std::system(first.c_str()), 0);
  const int pid = std::stoi(arap::test::read_file(dir / "pid"));
  // Wait until the export after the drag exists and a save newer than it holds the dragged pose.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
  arap::Positions saved;
  bool ready = false;
  while (!ready && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    if (!std::filesystem::exists(dir / "constraints.json") || !std::filesystem::exists(recovery)) continue;
    try {
      const Recovery r = load_recovery(recovery);
      const arap::Positions after = arap::load_mesh(dir / "after.obj").mesh.positions;
      if ((r.session.pose.array() == after.array()).all() && r.up == "+z") saved = r.session.pose, ready = true;
    } catch (const std::exception&) {  // between the pose and the JSON of one save
    }
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  std::cerr << arap::test::read_file(log);
  ASSERT_TRUE(ready) << "no recovery file with the dragged pose within two minutes";
  ASSERT_TRUE(std::filesystem::exists(recovery)) << "a killed editor leaves its recovery file";

  // No mesh on the command line: the recovery file names it.
  const auto restore = arap::test::write_file("restore.json", nlohmann::json{{"events", {
      {{"type", "screenshot"}, {"path", (dir / "restored.png").string()}},
      {{"type", "export"}, {"path", (dir / "restored.obj").string()}},
      {{"type", "save_constraints"}, {"path", (dir / "restored.json").string()}},
      {{"type", "quit"}}}}}.dump(1));
  const std::string second = std::string(ARAP_EXECUTABLE) + " edit --restore --validation --width 1280 --height 960 --recovery '" +
                             recovery + "' --script '" + restore.string() + "' > '" + (dir / "second.log").string() + "' 2>&1";
  const int status = std::system(second.c_str());
  std::cerr << arap::test::read_file(dir / "second.log");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const arap::Mesh restored = arap::load_mesh(dir / "restored.obj").mesh;
  EXPECT_TRUE((restored.triangles.array() == m.triangles.array()).all()) << "the cactus is open again";
  EXPECT_TRUE((restored.positions.array() == saved.array()).all()) << "the exact pose is back";
  EXPECT_EQ(arap::test::read_file(dir / "restored.json"), arap::test::read_file(dir / "constraints.json"));
  EXPECT_FALSE(std::filesystem::exists(recovery)) << "a normal exit removes the recovery file";
  EXPECT_FALSE(std::filesystem::exists(pose_path_of(recovery)));
  // The restored window frames the pose as `arap render --up z` does, and not as the default +Y would: the
  // silhouettes agree right of the panel and below it (a larger window than the first, so that the mesh
  // reaches past the panel's 520 x 500 pixels).
  const auto mask = [&](const std::filesystem::path& png) {
    int w = 0, h = 0, ch = 0;
    unsigned char* image = stbi_load(png.string().c_str(), &w, &h, &ch, 3);
    EXPECT_TRUE(image != nullptr && w == 1280 && h == 960) << png;
    std::vector<bool> covered;
    if (image == nullptr || w != 1280 || h != 960) return covered;
    const unsigned char* bg = image + 3 * (w * h - 1);  // the bottom-right corner
    for (int p = 0; p < w * h; ++p)
      covered.push_back(std::abs(image[3 * p] - bg[0]) + std::abs(image[3 * p + 1] - bg[1]) + std::abs(image[3 * p + 2] - bg[2]) > 6);
    stbi_image_free(image);
    return covered;
  };
  const auto render = [&](const char* up) {
    const auto out = dir / (std::string("render-") + up + ".png");
    const std::string command = std::string(ARAP_EXECUTABLE) + " render '" + (dir / "restored.obj").string() + "' --up " + up +
                                " --width 1280 --height 960 --validation --out '" + out.string() + "'";
    EXPECT_EQ(std::system(command.c_str()), 0) << command;
    return mask(out);
  };
  const std::vector<bool> shot = mask(dir / "restored.png"), z = render("z"), y = render("y");
  ASSERT_FALSE(shot.empty() || z.empty() || y.empty());
  int differ_z = 0, differ_y = 0, covered = 0;
  for (int row = 0; row < 960; ++row)
    for (int x = row < 540 ? 640 : 0; x < 1280; ++x) {
      const int p = row * 1280 + x;
      covered += shot[p];
      differ_z += shot[p] != z[p];
      differ_y += shot[p] != y[p];
    }
  EXPECT_GT(covered, 2000);
  EXPECT_LT(differ_z, covered / 50) << "the restored view is the Z-up one";
  EXPECT_GT(differ_y, covered / 5) << "(the +Y view differs)";
}

TEST(Editor, BadCommandLineInputIsAClearError) {
  // Loading bad constraints from the command line is an error with the file named, exit 1.
  const auto bad = arap::test::write_file("bad-constraints.json", R"({"fixed": [99999]})");
  ASSERT_EQ(run_editor({{{"type", "quit"}}}, "bad", "cactus.obj", "--constraints '" + bad.string() + "'"), 1);
  // A script with a bad event is refused before the window opens.
  EXPECT_EQ(run_editor({{{"type", "teleport"}}}, "unknown"), 1);
}

TEST(Editor, PShowsTheProfilerPanelAndTabOrAScreenshotWithoutThePanelsLeavesThemOut) {
  // The profiler opens at the top right (where the scene's background is otherwise): the screenshot with P
  // pressed is dark there with the panel, and without P it is not. Tab then hides it and the main panel (top
  // left) too, and leaves the mesh drawn.
  const std::string dir = arap::test::scratch_dir().string();
  struct Shares {
    double profiler, panel, mesh;
  };
  std::vector<Shares> shares;
  // 3: the panels shown, and the screenshot taken "without the panels" (Files).
  for (int keys = 0; keys <= 3; ++keys) {
    std::vector<Events> events;
    if (keys >= 1) events.push_back({{"frame", 3}, {"type", "key"}, {"key", "P"}});
    if (keys == 2) events.push_back({{"frame", 4}, {"type", "key"}, {"key", "Tab"}});
    if (keys == 3) {
      events.push_back({{"frame", 4}, {"type", "press"}, {"label", "Files"}});  // (collapsed until pressed)
      events.push_back({{"type", "press"}, {"label", "without the panels"}});
    }
    events.push_back({{"frame", 30}, {"type", "screenshot"}, {"path", dir + "/profiler.png"}});
    events.push_back({{"frame", 32}, {"type", "quit"}});
    ASSERT_EQ(run_editor(events, "profiler-" + std::to_string(keys)), 0);
    int w = 0, h = 0, ch = 0;
    unsigned char* shot = stbi_load((dir + "/profiler.png").c_str(), &w, &h, &ch, 3);
    ASSERT_NE(shot, nullptr);
    // ImGui's window background is darker than the scene's (0.16, 0.17, 0.20). The main panel, at the top
    // left, grows with its text (a GPU pass over 10 ms on a busy machine widens it past x = 500).
    const auto dark = [&](int x0, int x1, int y0, int y1) {
      int count = 0, area = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x, ++area) count += shot[3 * (y * w + x) + 2] < 40;
      return static_cast<double>(count) / area;
    };
    // The mesh: light grey, brighter than either background, round the middle (under the panel while it shows).
    int lit = 0;
    for (int y = h / 2 - 20; y < h / 2 + 20; ++y)
      for (int x = w / 2 - 20; x < w / 2 + 20; ++x) lit += shot[3 * (y * w + x)] > 120;
    shares.push_back({dark(w - 240, w - 20, 40, 150), dark(20, 300, 40, 150), lit / 1600.0});
    stbi_image_free(shot);
  }
  EXPECT_LT(shares[0].profiler, 0.05) << "no profiler without P";
  EXPECT_GT(shares[1].profiler, 0.5) << "the profiler panel with P";
  EXPECT_GT(shares[0].panel, 0.5) << "the main panel";
  EXPECT_LT(shares[2].profiler, 0.05) << "Tab hides the profiler";
  EXPECT_LT(shares[2].panel, 0.05) << "... and the main panel";
  EXPECT_GT(shares[2].mesh, 0.5) << "the mesh is drawn where the panel was";
  EXPECT_LT(shares[3].profiler, 0.05) << "a screenshot without the panels";
  EXPECT_LT(shares[3].panel, 0.05);
  EXPECT_GT(shares[3].mesh, 0.5);
}

// The medians over a screenshot's mesh pixels (brighter than the background) of red / blue left of the
// middle column and blue / red right of it.
std::pair<double, double> red_blue_sides(const std::string& png) {
  int w = 0, h = 0, ch = 0;
  unsigned char* shot = stbi_load(png.c_str(), &w, &h, &ch, 3);
  EXPECT_NE(shot, nullptr) << png;
  if (shot == nullptr) return {0.0, 0.0};
  std::vector<double> left, right;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const unsigned char* p = shot + 3 * (y * w + x);
      if (std::max({p[0], p[1], p[2]}) < 90) continue;
      if (x < w / 2 - 4) left.push_back((p[0] + 1.0) / (p[2] + 1.0));
      if (x > w / 2 + 4) right.push_back((p[2] + 1.0) / (p[0] + 1.0));
    }
  stbi_image_free(shot);
  EXPECT_GT(left.size(), 300u) << png;
  EXPECT_GT(right.size(), 300u) << png;
  for (auto* v : {&left, &right})
    if (!v->empty()) std::nth_element(v->begin(), v->begin() + static_cast<std::ptrdiff_t>(v->size() / 2), v->end());
  return {left.empty() ? 0.0 : left[left.size() / 2], right.empty() ? 0.0 : right[right.size() / 2]};
}

// The editor opens `mesh` (red on the left of the middle, blue on the right) with the file's colours on, and
// V turns them off. The editor's first view is render's default, which puts the box's centre at the middle column.
void expect_red_and_blue_until_v(const std::filesystem::path& mesh, const std::string& name) {
  const std::string dir = arap::test::scratch_dir().string();
  const std::vector<Events> events = {{{"frame", 3}, {"type", "key"}, {"key", "Tab"}},
                                      {{"frame", 6}, {"type", "screenshot"}, {"path", dir + "/" + name + "-on.png"}},
                                      {{"frame", 8}, {"type", "key"}, {"key", "V"}},
                                      {{"frame", 11}, {"type", "screenshot"}, {"path", dir + "/" + name + "-off.png"}},
                                      {{"frame", 13}, {"type", "quit"}}};
  ASSERT_EQ(run_editor(events, name, mesh.string()), 0);
  const auto [left, right] = red_blue_sides(dir + "/" + name + "-on.png");
  EXPECT_GT(left, 3.0) << "red on the left";
  EXPECT_GT(right, 3.0) << "blue on the right";
  const auto [grey_left, grey_right] = red_blue_sides(dir + "/" + name + "-off.png");
  EXPECT_NEAR(grey_left, 1.0, 0.3) << "V: the surface's grey";
  EXPECT_NEAR(grey_right, 1.0, 0.3);
}

TEST(Editor, DrawsAFilesFaceColoursAndVHidesThem) {
  expect_red_and_blue_until_v(arap::test::cactus_red_left_blue_right("editor-faces.off"), "editor-faces");
}

TEST(Editor, DrawsAFilesTextureAndVHidesIt) {
  expect_red_and_blue_until_v(arap::test::cactus_textured_red_left_blue_right("editor-textured.obj"), "editor-textured");
}

TEST(Editor, ProfileRunsInAWindowToo) {
  const auto report = arap::test::scratch_dir() / "profile-window.json";
  const std::string command = std::string(ARAP_EXECUTABLE) + " profile '" + (arap::test::source_dir() / "assets/cactus.obj").string() +
                              "' --window --frames 30 --width 320 --height 240 --validation --out '" + report.string() + "'";
  ASSERT_EQ(std::system(command.c_str()), 0);
  const nlohmann::json j = nlohmann::json::parse(arap::test::read_file(report));
  EXPECT_EQ(j["frames"], 30);
  EXPECT_EQ(j["window"], true);
  EXPECT_GT(j["solver_latency_ms"]["count"].get<int>(), 5);
}

}  // namespace
}  // namespace engine

// The editor's gestures without a window or a GPU: Editor driven through its input methods (the ones the
// GLFW callbacks and scripts call), with a CPU ray cast as its pick. Every expectation is measured with
// the tests' own camera model (pinhole.h): a drag moves the handle with the cursor by the world size of
// the pixels at the grab depth, an alt-drag turns the group by the angle the cursor turns on screen, the
// camera gestures move the picture with the mouse, and paint, erase and groups touch the vertices under
// the brush only.
#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "arap/constraints.h"
#include "arap/generate.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "engine/editor/editor.h"
#include "engine/editor/mirror.h"
#include "engine/editor/recovery.h"
#include "engine/render/heat_map.h"
#include "shared.h"
#include "pinhole.h"
#include "test_support.h"

namespace engine {
namespace {

constexpr int width = 800, height = 600;

Eigen::Vector3d eigen(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

class EditorState : public ::testing::Test {
 protected:
  void SetUp() override {
    mesh_ = arap::load_mesh(arap::test::source_dir() / "assets/bar.obj").mesh;
    editor_ = std::make_unique<Editor>(mesh_, [this](double x, double y) { return pick(x, y); });
    editor_->set_viewport(width, height);
  }

  test::Pinhole model() const {
    const Camera c = editor_->camera();
    return test::Pinhole(eigen(c.eye), eigen(c.target), eigen(c.up), c.fov_y_degrees, width, height);
  }
  arap::Positions pose() const {
    // What the GPU would draw, back in world coordinates.
    const std::vector<float>& p = editor_->positions();
    arap::Positions out(mesh_.vertex_count(), 3);
    for (int v = 0; v < mesh_.vertex_count(); ++v) {
      const std::size_t i = static_cast<std::size_t>(3 * v);
      const glm::dvec3 w = editor_->render_frame().to_world(glm::dvec3(p[i], p[i + 1], p[i + 2]));
      for (int k = 0; k < 3; ++k) out(v, k) = w[k];
    }
    return out;
  }
  // The pick the editor gets: the nearest triangle under the pixel and its corner nearest the hit.
  std::optional<PickHit> pick(double x, double y) const {
    const test::Pinhole cam = model();
    const arap::Positions p = pose();
    const Eigen::Vector3d d = cam.direction(x, y);
    const test::RayHit hit = test::cast_ray(p, mesh_.triangles, cam.eye, d);
    if (hit.triangle < 0) return std::nullopt;
    const Eigen::Vector3d at = cam.eye + hit.t * d;
    PickHit out;
    out.triangle = hit.triangle;
    double best = 1e300;
    for (int k = 0; k < 3; ++k) {
      const int v = mesh_.triangles(hit.triangle, k);
      const double dist = (p.row(v).transpose() - at).norm();
      if (dist < best) best = dist, out.vertex = v;
    }
    out.position = {at.x(), at.y(), at.z()};
    return out;
  }

  Eigen::Vector2d pixel_of(int v) const { return model().pixel(pose().row(v).transpose()); }
  // The vertex of the bar's front face (largest z) nearest its centre line at height y.
  int front_vertex(double y) const {
    const double front = mesh_.positions.col(2).maxCoeff();
    int best = -1;
    for (int v = 0; v < mesh_.vertex_count(); ++v)
      if (mesh_.positions(v, 2) == front &&
          (best < 0 || std::abs(mesh_.positions(v, 0)) + std::abs(mesh_.positions(v, 1) - y) <
                           std::abs(mesh_.positions(best, 0)) + std::abs(mesh_.positions(best, 1) - y)))
        best = v;
    EXPECT_GE(best, 0);
    return best;
  }

  void press(const Eigen::Vector2d& at, MouseButton b = MouseButton::left, Mods mods = {}) {
    editor_->mouse_move(at.x(), at.y());
    editor_->mouse_button(b, true, mods);
  }
  // Moves in ten steps from the current press to `to`, then releases.
  void drag_to(const Eigen::Vector2d& from, const Eigen::Vector2d& to, MouseButton b = MouseButton::left) {
    for (int k = 1; k <= 10; ++k) {
      const Eigen::Vector2d p = from + (to - from) * (k / 10.0);
      editor_->mouse_move(p.x(), p.y());
    }
    editor_->mouse_button(b, false, {});
  }
  // Where an alt-drag takes a handle group: its centroid, the centroid's pixel, and the offset from it
  // of the handle vertex in view farthest from it on screen.
  struct TurnGrip {
    Eigen::Vector3d centroid;
    Eigen::Vector2d centre, offset;
  };
  TurnGrip turn_grip(const std::map<int, Eigen::Vector3d>& group) const {
    TurnGrip g{Eigen::Vector3d::Zero(), {}, Eigen::Vector2d::Zero()};
    for (const auto& [v, t] : group) g.centroid += t;
    g.centroid /= static_cast<double>(group.size());
    const test::Pinhole cam = model();
    g.centre = cam.pixel(g.centroid);
    for (int v : test::visible_vertices(pose(), mesh_.triangles, cam, 2.0))
      if (group.count(v) && (pixel_of(v) - g.centre).norm() > g.offset.norm()) g.offset = pixel_of(v) - g.centre;
    return g;
  }
  // A brush stroke with `tool` along the given pixels; returns them.
  std::vector<Eigen::Vector2d> stroke(int glfw_key, const std::vector<Eigen::Vector2d>& points) {
    editor_->key(glfw_key, {});
    press(points.front());
    for (const auto& p : points) editor_->mouse_move(p.x(), p.y());
    editor_->mouse_button(MouseButton::left, false, {});
    editor_->key(GLFW_KEY_0, {});
    return points;
  }
  std::vector<Eigen::Vector2d> line_through(int v, double half_width, int steps = 6) const {
    std::vector<Eigen::Vector2d> out;
    const Eigen::Vector2d c = pixel_of(v);
    for (int k = -steps; k <= steps; ++k) out.push_back(c + Eigen::Vector2d(half_width * k / steps, 0));
    return out;
  }
  double distance_to(const Eigen::Vector2d& px, const std::vector<Eigen::Vector2d>& points) const {
    double d = 1e300;
    for (const auto& p : points) d = std::min(d, (p - px).norm());
    return d;
  }
  std::set<int> fixed() const {
    const arap::Constraints c = editor_->constraints();
    return {c.fixed.begin(), c.fixed.end()};
  }
  static std::set<int> keys(const std::map<int, Eigen::Vector3d>& m) {
    std::set<int> out;
    for (const auto& [v, p] : m) out.insert(v);
    return out;
  }
  std::map<int, Eigen::Vector3d> handles() const {
    std::map<int, Eigen::Vector3d> out;
    for (const auto& h : editor_->constraints().handles) out[h.vertex] = h.position;
    return out;
  }

  // Fixed at the bottom, a handle at the top: returns the top vertex the handle was painted on.
  int paint_bar() {
    stroke(GLFW_KEY_1, line_through(front_vertex(0.1), 60));
    const int top = front_vertex(3.9);

    stroke(GLFW_KEY_2, line_through(top, 10, 2));
    return top;
  }
  // paint_bar, the solve of its constraints, and a drag of the handle by `by` pixels (not waited for).
  void drag_painted_bar(const Eigen::Vector2d& by) {
    const int top = paint_bar();
    ASSERT_TRUE(editor_->wait_solver(60));
    const Eigen::Vector2d start = pixel_of(top);
    press(start);
    drag_to(start, start + by);
  }

  arap::Mesh mesh_;
  std::unique_ptr<Editor> editor_;
};

TEST_F(EditorState, PaintTouchesOnlyTheVerticesUnderTheBrush) {
  const std::vector<Eigen::Vector2d> path = stroke(GLFW_KEY_1, line_through(front_vertex(1.0), 60));
  const std::set<int> painted = fixed();
  ASSERT_GT(painted.size(), 5u);
  for (int v : painted)
    EXPECT_LE(distance_to(pixel_of(v), path), editor_->brush_radius + 1e-6) << "vertex " << v << " outside the brush";
  // Every vertex in plain view well inside the brush was painted.
  const test::Pinhole cam = model();
  int inside = 0;
  for (int v : test::visible_vertices(pose(), mesh_.triangles, cam, 2.0))
    if (distance_to(cam.pixel(pose().row(v).transpose()), path) < editor_->brush_radius - 1.0) {
      ++inside;
      EXPECT_TRUE(painted.count(v)) << "vertex " << v << " under the brush was not painted";
    }
  EXPECT_GE(inside, 5);
  EXPECT_TRUE(handles().empty());
}

TEST_F(EditorState, PlusAndMinusGrowAndShrinkThePaintedRegionByRingsOfEdges) {
  // The reference: the mesh's edges as neighbour sets, and rings as breadth-first distance from the region.
  std::vector<std::set<int>> next(static_cast<std::size_t>(mesh_.vertex_count()));
  for (int f = 0; f < mesh_.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh_.triangles(f, k), b = mesh_.triangles(f, (k + 1) % 3);
      next[static_cast<std::size_t>(a)].insert(b);
      next[static_cast<std::size_t>(b)].insert(a);
    }
  const auto within = [&](const std::set<int>& from, int rings, const std::set<int>& blocked) {
    std::set<int> reached = from, front = from;
    for (int r = 0; r < rings; ++r) {
      std::set<int> ahead;
      for (int v : front)
        for (int w : next[static_cast<std::size_t>(v)])
          if (!reached.count(w) && !blocked.count(w)) ahead.insert(w);
      reached.insert(ahead.begin(), ahead.end());
      front = ahead;
    }
    return reached;
  };
  drag_painted_bar({80, 0});
  ASSERT_TRUE(editor_->wait_solver(60));
  const std::set<int> fixed_before = fixed(), handle_before = keys(handles());
  ASSERT_FALSE(fixed_before.empty());
  ASSERT_FALSE(handle_before.empty());
  const arap::Positions posed = editor_->session().pose;
  const std::uint64_t version = editor_->session_version();
  EXPECT_FALSE(editor_->grow_region(1)) << "the drag tool has no region";
  EXPECT_EQ(editor_->session_version(), version);

  // "+" twice on the handle group: two rings, taken from the free vertices only, each staying where it is.
  editor_->key(GLFW_KEY_2, {});
  editor_->character('+');
  editor_->character('=');
  const std::map<int, Eigen::Vector3d> grown = handles();
  EXPECT_EQ(keys(grown), within(handle_before, 2, fixed_before));
  // The panel's counts follow.
  EXPECT_EQ(editor_->group_size(0), static_cast<int>(grown.size()));
  EXPECT_EQ(editor_->fixed_count(), static_cast<int>(fixed_before.size()));
  EXPECT_GT(grown.size(), handle_before.size() + 10);
  for (const auto& [v, target] : grown)
    if (!handle_before.count(v)) {
      EXPECT_EQ(target, posed.row(v).transpose()) << "new handle " << v << " stays where it is";
    }
  EXPECT_EQ(fixed(), fixed_before);

  // "-" frees the vertices with an edge out of the group.
  editor_->character('-');
  std::set<int> interior;
  for (const auto& [v, target] : grown)
    if (std::all_of(next[static_cast<std::size_t>(v)].begin(), next[static_cast<std::size_t>(v)].end(),
                    [&](int w) { return grown.count(w) > 0; }))
      interior.insert(v);
  EXPECT_EQ(keys(handles()), interior);
  // A "+" typed into one of the panel's fields, and any other character, leave the region as it is.
  editor_->ui_wants_keyboard = true;
  editor_->character('+');
  editor_->ui_wants_keyboard = false;
  editor_->character('*');
  EXPECT_EQ(keys(handles()), interior);

  // Undo takes back one ring at a time.
  ASSERT_TRUE(editor_->undo());
  EXPECT_EQ(keys(handles()), keys(grown));
  ASSERT_TRUE(editor_->undo());
  ASSERT_TRUE(editor_->undo());
  EXPECT_EQ(keys(handles()), handle_before);
  // All the rings (the panel's "fill"): every free vertex the group reaches, in one step.
  ASSERT_TRUE(editor_->grow_region(std::numeric_limits<int>::max()));
  EXPECT_EQ(keys(handles()), within(handle_before, mesh_.vertex_count(), fixed_before));
  ASSERT_TRUE(editor_->undo());
  EXPECT_FALSE(editor_->grow_region(0));

  // The fixed region grown as far as it goes takes every free vertex but leaves the handles alone.
  editor_->key(GLFW_KEY_1, {});
  EXPECT_TRUE(editor_->grow_region(10'000));
  std::set<int> all;
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (!handle_before.count(v)) all.insert(v);
  EXPECT_EQ(fixed(), all);
  EXPECT_EQ(keys(handles()), handle_before);
  EXPECT_EQ(editor_->fixed_count(), static_cast<int>(all.size()));
  EXPECT_EQ(editor_->group_size(0), static_cast<int>(handle_before.size()));
  editor_->new_handle_group();
  EXPECT_EQ(editor_->group_size(1), 0);
  EXPECT_FALSE(editor_->grow_region(1)) << "nothing left to take";
  ASSERT_TRUE(editor_->undo());
  EXPECT_EQ(fixed(), fixed_before);
}

TEST_F(EditorState, ACtrlDragBoxTakesTheVerticesInViewInsideItOrEveryOneThroughTheMesh) {
  const test::Pinhole cam = model();
  // The vertices the test's camera model draws inside the box: `sure` those more than 1e-6 pixels inside,
  // `maybe` those within 1e-6 of it too (an edge's rounding may go either way).
  const auto drawn_in = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, double margin) {
    const Eigen::Vector2d lo = a.cwiseMin(b).array() + margin, hi = a.cwiseMax(b).array() - margin;
    std::set<int> in;
    for (int v = 0; v < mesh_.vertex_count(); ++v) {
      const Eigen::Vector2d px = cam.pixel(mesh_.positions.row(v).transpose());
      if ((px.array() >= lo.array()).all() && (px.array() <= hi.array()).all()) in.insert(v);
    }
    return in;
  };
  const auto box = [&](int glfw_key, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    editor_->key(glfw_key, {});
    Mods ctrl;
    ctrl.ctrl = true;
    press(a, MouseButton::left, ctrl);
    editor_->mouse_move(b.x(), b.y());
    const auto shown = editor_->selection_box();
    EXPECT_TRUE(shown && shown->first == glm::dvec2(a.x(), a.y()) && shown->second == glm::dvec2(b.x(), b.y()));
    editor_->mouse_button(MouseButton::left, false, {});
    EXPECT_FALSE(editor_->selection_box());
    editor_->key(GLFW_KEY_0, {});
  };
  const auto within = [](const std::set<int>& got, const std::set<int>& sure, const std::set<int>& maybe) {
    return std::includes(got.begin(), got.end(), sure.begin(), sure.end()) &&
           std::includes(maybe.begin(), maybe.end(), got.begin(), got.end());
  };
  // The bottom of the bar (y up to 0.6), drawn from the front. By default the box takes what is in view:
  // every vertex the test's ray cast sees plainly, none that the front hides.
  const Eigen::Vector2d a = cam.pixel({-1, 0.6, 0.5}), b = cam.pixel({1, -0.3, 0.5});
  box(GLFW_KEY_1, a, b);
  {
    const std::set<int> in_view = fixed(), inside = drawn_in(a, b, 1e-6);
    int plain = 0;
    for (int v : test::visible_vertices(mesh_.positions, mesh_.triangles, cam, 2.0))
      if (inside.count(v)) {
        ++plain;
        EXPECT_TRUE(in_view.count(v)) << "vertex " << v << " in plain view";
      }
    EXPECT_GE(plain, 10);
    const Eigen::Vector3d lo = mesh_.positions.colwise().minCoeff(), hi = mesh_.positions.colwise().maxCoeff();
    for (int v : in_view) {
      const Eigen::Vector3d p = mesh_.positions.row(v).transpose();
      const double distance = (p - cam.eye).norm();
      const test::RayHit hit = test::cast_ray(mesh_.positions, mesh_.triangles, cam.eye, (p - cam.eye) / distance, v);
      EXPECT_FALSE(hit.triangle >= 0 && hit.t < distance - 0.02 * (hi - lo).norm()) << "vertex " << v << " is hidden";
    }
    EXPECT_TRUE(std::none_of(in_view.begin(), in_view.end(), [&](int v) { return mesh_.positions(v, 2) == -0.5; }));
  }
  editor_->key(GLFW_KEY_Z, Mods{false, true, false});
  ASSERT_TRUE(fixed().empty());
  // Through the mesh: the box fixes the bottom's back face (z = -0.5) too.
  editor_->box_through = true;
  box(GLFW_KEY_1, a, b);
  const std::set<int> bottom = fixed(), sure = drawn_in(a, b, 1e-6);
  EXPECT_TRUE(within(bottom, sure, drawn_in(a, b, -1e-6)));
  EXPECT_GT(sure.size(), 40u);
  EXPECT_TRUE(std::any_of(bottom.begin(), bottom.end(), [&](int v) { return mesh_.positions(v, 2) == -0.5; }))
      << "the box reaches through the mesh";
  for (int v : bottom) EXPECT_LT(mesh_.positions(v, 1), 0.6 + 1e-9) << "vertex " << v;
  // The top as a second handle group: its targets are where the vertices are.
  editor_->key(GLFW_KEY_N, {});
  const Eigen::Vector2d c = cam.pixel({-1, 4.5, 0.5}), d = cam.pixel({1, 3.5, 0.5});
  box(GLFW_KEY_2, c, d);
  std::set<int> top;
  for (const auto& h : editor_->constraints().handles) {
    EXPECT_EQ(h.group, 1);
    EXPECT_EQ(h.position, mesh_.positions.row(h.vertex).transpose());
    top.insert(h.vertex);
  }
  EXPECT_TRUE(within(top, drawn_in(c, d, 1e-6), drawn_in(c, d, -1e-6)));
  EXPECT_FALSE(top.empty());
  // Erasing the bottom's left half frees it alone; undo brings it back.
  const Eigen::Vector2d e = cam.pixel({-1, 0.6, 0.5}), f = cam.pixel({0.0, -0.3, 0.5});
  box(GLFW_KEY_3, e, f);
  const std::set<int> erased = drawn_in(e, f, -1e-6);
  std::set<int> kept;
  std::set_difference(bottom.begin(), bottom.end(), erased.begin(), erased.end(), std::inserter(kept, kept.begin()));
  const std::set<int> after = fixed();
  EXPECT_LT(after.size(), bottom.size());
  EXPECT_TRUE(std::includes(after.begin(), after.end(), kept.begin(), kept.end()));
  editor_->key(GLFW_KEY_Z, Mods{false, true, false});
  EXPECT_EQ(fixed(), bottom);
  // A box in empty space changes nothing.
  box(GLFW_KEY_1, {2, 2}, {30, 30});
  EXPECT_EQ(fixed(), bottom);
  // A box far past the window's edges (a drag may run off it, and a script anywhere) takes what is in view,
  // with a depth buffer of the window, not of the box.
  editor_->box_through = false;
  box(GLFW_KEY_1, {-1e9, -1e9}, {1e9, 1e9});
  const std::set<int> all = fixed();
  for (int v : test::visible_vertices(mesh_.positions, mesh_.triangles, cam, 2.0)) EXPECT_TRUE(all.count(v)) << "vertex " << v;
  for (int v : all) EXPECT_TRUE(bottom.count(v) || mesh_.positions(v, 2) > -0.5) << "vertex " << v << " of the back";
}

// A lasso (L) is a free outline: a "C" round the bar's lower half, whose notch from the right leaves the
// vertices in it alone, as a box round the same points would not.
TEST_F(EditorState, ALassoTakesTheVerticesInsideItsOutlineAndNotThoseInItsNotch) {
  const test::Pinhole cam = model();
  std::vector<Eigen::Vector2d> outline;
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{
           {-0.8, -0.3}, {0.8, -0.3}, {0.8, 0.95}, {-0.1, 0.95}, {-0.1, 1.55}, {0.8, 1.55}, {0.8, 2.3}, {-0.8, 2.3}})
    outline.push_back(cam.pixel({x, y, 0.5}));
  // The test's reference: the winding number about the outline, and the distance to its nearest edge.
  const auto winding = [&](const Eigen::Vector2d& p) {
    double turn = 0;
    for (std::size_t k = 0; k < outline.size(); ++k) {
      const Eigen::Vector2d a = outline[k] - p, b = outline[(k + 1) % outline.size()] - p;
      turn += std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
    }
    return std::lround(turn / (2 * EIGEN_PI));
  };
  const auto edge_distance = [&](const Eigen::Vector2d& p) {
    double best = 1e300;
    for (std::size_t k = 0; k < outline.size(); ++k) {
      const Eigen::Vector2d a = outline[k], d = outline[(k + 1) % outline.size()] - a;
      const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + t * d - p).norm());
    }
    return best;
  };
  std::set<int> sure, maybe, notch;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const Eigen::Vector2d px = cam.pixel(mesh_.positions.row(v).transpose());
    const bool in = winding(px) != 0, near = edge_distance(px) < 1e-6;
    if (in && !near) sure.insert(v);
    if (in || near) maybe.insert(v);
    const Eigen::RowVector3d q = mesh_.positions.row(v);
    if (q.z() == 0.5 && q.x() > 0.05 && q.y() > 1.05 && q.y() < 1.45) notch.insert(v);
  }
  ASSERT_GT(sure.size(), 100u);
  ASSERT_GT(notch.size(), 3u);
  const auto lasso = [&] {
    Mods ctrl;
    ctrl.ctrl = true;
    editor_->key(GLFW_KEY_1, {});
    press(outline[0], MouseButton::left, ctrl);
    EXPECT_FALSE(editor_->selection_box()) << "a lasso, not a box";
    for (std::size_t k = 1; k <= outline.size(); ++k)
      for (int step = 1; step <= 10; ++step) {
        const Eigen::Vector2d p = outline[k - 1] + (outline[k % outline.size()] - outline[k - 1]) * (step / 10.0);
        editor_->mouse_move(p.x(), p.y());
      }
    const std::vector<glm::dvec2> shown = editor_->selection_lasso();
    EXPECT_GT(shown.size(), 40u) << "the outline so far, drawn while the button is held";
    EXPECT_EQ(shown.front(), glm::dvec2(outline[0].x(), outline[0].y()));
    editor_->mouse_button(MouseButton::left, false, {});
    EXPECT_TRUE(editor_->selection_lasso().empty());
    editor_->key(GLFW_KEY_0, {});
  };
  EXPECT_FALSE(editor_->lasso);
  editor_->key(GLFW_KEY_L, {});
  ASSERT_TRUE(editor_->lasso);
  editor_->box_through = true;
  lasso();
  const std::set<int> got = fixed();
  EXPECT_TRUE(std::includes(got.begin(), got.end(), sure.begin(), sure.end()));
  EXPECT_TRUE(std::includes(maybe.begin(), maybe.end(), got.begin(), got.end()));
  for (int v : notch) EXPECT_FALSE(got.count(v)) << "vertex " << v << " in the notch";
  // In view (the default): the front's vertices inside, none of the back's.
  editor_->key(GLFW_KEY_Z, Mods{false, true, false});
  ASSERT_TRUE(fixed().empty());
  editor_->box_through = false;
  lasso();
  const std::set<int> front = fixed();
  EXPECT_GT(front.size(), 40u);
  for (int v : front) {
    EXPECT_TRUE(maybe.count(v)) << "vertex " << v;
    EXPECT_NE(mesh_.positions(v, 2), -0.5) << "vertex " << v << " is on the back";
  }
  // A drag far past the window (as a script may send): a triangle with a corner 1e12 pixels down, which takes
  // the bar's vertices right of the line from (0, 0) to that corner.
  editor_->key(GLFW_KEY_Z, Mods{false, true, false});
  ASSERT_TRUE(fixed().empty());
  editor_->box_through = true;
  Mods ctrl;
  ctrl.ctrl = true;
  editor_->key(GLFW_KEY_1, {});
  const Eigen::Vector2d top_left = cam.pixel({0.0, 4.5, 0.5}), top_right = cam.pixel({3.0, 4.5, 0.5});
  press(top_left, MouseButton::left, ctrl);
  editor_->mouse_move(top_right.x(), top_right.y());
  editor_->mouse_move(top_left.x(), 1e12);
  editor_->mouse_button(MouseButton::left, false, {});
  const std::set<int> far = fixed();
  int right = 0;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const Eigen::Vector2d px = cam.pixel(mesh_.positions.row(v).transpose());
    if (std::abs(px.x() - top_left.x()) < 1e-3 || px.y() < top_left.y()) continue;
    EXPECT_EQ(far.count(v) == 1, px.x() > top_left.x()) << "vertex " << v;
    right += px.x() > top_left.x();
  }
  EXPECT_GT(right, 100);
  editor_->key(GLFW_KEY_0, {});
  // L again: ctrl + drag boxes.
  editor_->key(GLFW_KEY_L, {});
  EXPECT_FALSE(editor_->lasso);
}

TEST_F(EditorState, DragMovesTheHandleWithTheCursor) {
  const int top = paint_bar();
  const std::set<int> fixed_set = fixed();
  const std::map<int, Eigen::Vector3d> before = handles();
  ASSERT_FALSE(before.empty());
  for (const auto& [v, target] : before) {
    EXPECT_LE(distance_to(pixel_of(v), line_through(top, 10, 2)), editor_->brush_radius + 1e-6);
    EXPECT_EQ(target, mesh_.positions.row(v).transpose()) << "a new handle stays where it is";
    EXPECT_FALSE(fixed_set.count(v));
  }
  for (int v : fixed_set) EXPECT_LT(mesh_.positions(v, 1), 1.0) << "fixed vertex " << v << " is outside the painted bottom";
  ASSERT_TRUE(editor_->wait_solver(60));

  // +120 px right and then 60 px down: the handle moves by that many pixels' world size at the grab
  // depth, along the camera's right and down.
  const test::Pinhole cam = model();
  const Eigen::Vector2d start = pixel_of(top);
  const std::optional<PickHit> grab = pick(start.x(), start.y());
  ASSERT_TRUE(grab);
  const double pixel = cam.pixel_size(cam.depth(eigen(grab->position)));
  press(start);
  drag_to(start, start + Eigen::Vector2d(120, 60));
  const std::map<int, Eigen::Vector3d> after = handles();
  ASSERT_EQ(after.size(), before.size());
  const Eigen::Vector3d expected = pixel * (120 * cam.right - 60 * cam.up);
  for (const auto& [v, target] : after) {
    const Eigen::Vector3d moved = target - before.at(v);
    EXPECT_LE((moved - expected).norm(), 0.1 * expected.norm())
        << "vertex " << v << " moved " << moved.transpose() << ", expected " << expected.transpose();
  }
  ASSERT_TRUE(editor_->wait_solver(60));
  const PublishedPose* p = editor_->last_pose();
  ASSERT_NE(p, nullptr);
  for (int v : fixed_set) EXPECT_EQ(p->exact.row(v), mesh_.positions.row(v)) << "fixed vertex " << v;
  for (const auto& [v, target] : after) EXPECT_LT((p->exact.row(v).transpose() - target).norm(), 1e-9) << "handle " << v;
}

TEST_F(EditorState, ADragSettlesAtTheToleranceNotAtAHiddenCap) {
  // The plain method needs hundreds of iterations for this drag: the editor's solve runs until the
  // tolerance is met and says so, and the pose is the one a direct solve to the tolerance reaches.
  arap::SolverOptions o = editor_->solver_options();
  EXPECT_GE(o.max_iterations, 10000) << "the editor's cap is a safety net, far above a settle";
  o.acceleration = arap::Acceleration::none;
  editor_->set_solver_options(o);
  drag_painted_bar({200, 150});
  ASSERT_TRUE(editor_->wait_solver(120));
  const PublishedPose* p = editor_->last_pose();
  ASSERT_NE(p, nullptr);
  EXPECT_EQ(p->stop, SolveStop::converged);
  EXPECT_TRUE(p->converged);
  EXPECT_GT(p->iterations, 100);
  EXPECT_GE(editor_->settle_seconds(), 0.0) << "the settled pose arrived";
  EXPECT_LE(editor_->settle_seconds(), editor_->seconds_since_input());
  ASSERT_FALSE(editor_->settle_history().empty());
  EXPECT_EQ(editor_->settle_history().back(), editor_->settle_seconds());

  const arap::Constraints c = editor_->constraints();
  arap::SolverOptions reference = o;
  reference.tolerance = 1e-12;
  reference.max_iterations = 100000;
  arap::Solver direct(mesh_, reference);
  direct.set_constraints(c.fixed, c.handle_vertices());
  direct.set_targets(c.handle_positions());
  const double e_star = direct.solve().energy.back();
  EXPECT_LT(direct.energy_of(p->exact), e_star * (1 + 1e-3)) << p->iterations << " iterations";
}

TEST_F(EditorState, TheHeatMapColoursFreeVerticesByTheirRigidity) {
  drag_painted_bar({150, 0});
  editor_->key(GLFW_KEY_H, {});
  ASSERT_TRUE(editor_->rigidity_map());
  ASSERT_TRUE(editor_->wait_solver(60));
  const PublishedPose* p = editor_->last_pose();
  ASSERT_NE(p, nullptr);
  ASSERT_EQ(p->rigidity.size(), static_cast<std::size_t>(mesh_.vertex_count()));
  // The published values are the solver's for the shown pose, computed afresh here.
  arap::Solver reference(mesh_);
  reference.set_pose(p->exact);
  reference.refit_rotations();
  const Eigen::VectorXd expected = reference.vertex_energies(true);
  double top_value = 0;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    EXPECT_NEAR(p->rigidity[static_cast<std::size_t>(v)], expected[v], 1e-6 * expected.maxCoeff() + 1e-12) << "vertex " << v;
    top_value = std::max(top_value, expected[v]);
  }
  ASSERT_GT(top_value, 0.0);
  // Free vertices carry their colour on the scale, constrained ones their state colour.
  const double scale = editor_->rigidity_scale();
  EXPECT_GT(scale, 0.0);
  EXPECT_LE(scale, top_value);
  const std::set<int> fixed_set = fixed();
  const std::map<int, Eigen::Vector3d> handle_set = handles();
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const std::uint32_t f = editor_->flags()[static_cast<std::size_t>(v)];
    if (fixed_set.count(v) || handle_set.count(v)) {
      EXPECT_EQ(f & VERTEX_COLOURED, 0u) << "vertex " << v;
    } else if ((f & VERTEX_HOVERED) == 0) {
      EXPECT_EQ(f, coloured_flags(viridis(p->rigidity[static_cast<std::size_t>(v)] / scale))) << "vertex " << v;
    }
  }
  // A fixed scale recolours at once.
  const double fixed_top = 4 * scale;
  editor_->set_rigidity_scale(fixed_top);
  EXPECT_EQ(editor_->rigidity_scale(), fixed_top);
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const std::uint32_t f = editor_->flags()[static_cast<std::size_t>(v)];
    if ((f & VERTEX_COLOURED) != 0 && (f & VERTEX_HOVERED) == 0) {
      EXPECT_EQ(f, coloured_flags(viridis(p->rigidity[static_cast<std::size_t>(v)] / fixed_top))) << "vertex " << v;
    }
  }
  editor_->set_rigidity_scale(0);
  EXPECT_EQ(editor_->rigidity_scale(), scale);
  editor_->key(GLFW_KEY_H, {});
  EXPECT_FALSE(editor_->rigidity_map());
  for (std::uint32_t f : editor_->flags()) EXPECT_EQ(f & VERTEX_COLOURED, 0u);
}

TEST_F(EditorState, TheFileFaceColoursShowUnderTheStatesUntilVOrTheHeatMapTakesTheirPlace) {
  arap::Colours faces(mesh_.triangle_count(), 3);
  for (int f = 0; f < mesh_.triangle_count(); ++f) faces.row(f) = Eigen::RowVector3f(f % 2, 0.5f, 1 - f % 2);
  const auto path = arap::test::scratch_dir() / "bar-faces.off";
  arap::save_mesh(path, mesh_, {}, faces);
  editor_->set_source(arap::load_mesh(path).source);
  ASSERT_TRUE(editor_->has_face_colours());
  EXPECT_FALSE(editor_->has_vertex_colours());
  EXPECT_TRUE(editor_->has_file_colours());
  EXPECT_TRUE(editor_->face_colours_shown()) << "shown from the start";
  for (std::uint32_t f : editor_->flags()) EXPECT_EQ(f & VERTEX_COLOURED, 0u) << "the surface's, not the vertices'";
  editor_->key(GLFW_KEY_V, {});
  EXPECT_FALSE(editor_->face_colours_shown());
  editor_->key(GLFW_KEY_V, {});
  EXPECT_TRUE(editor_->face_colours_shown());
  editor_->key(GLFW_KEY_H, {});
  EXPECT_FALSE(editor_->face_colours_shown()) << "the heat map takes their place";
  editor_->key(GLFW_KEY_H, {});
  EXPECT_TRUE(editor_->face_colours_shown());
  // Another mesh's colours (a row count other than the triangles') are not this mesh's.
  editor_->set_source(arap::parse_mesh("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 255 0 0\n", arap::MeshFormat::off, "one.off").source);
  EXPECT_FALSE(editor_->has_face_colours());
  EXPECT_FALSE(editor_->face_colours_shown());
}

TEST_F(EditorState, TheFileVertexColoursShowOnFreeVerticesUntilVOrTheHeatMapTakesTheirPlace) {
  // The bar written with a colour that varies with the height, read back as the editor's source.
  arap::Colours colours(mesh_.vertex_count(), 3);
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    colours.row(v) = Eigen::RowVector3f(static_cast<float>(mesh_.positions(v, 1) / 4.0), 0.5f, 1.0f - static_cast<float>(mesh_.positions(v, 1) / 4.0));
  const auto path = arap::test::scratch_dir() / "bar-rgb.ply";
  arap::save_mesh(path, mesh_, colours);
  const arap::LoadedMesh loaded = arap::load_mesh(path);
  EXPECT_FALSE(editor_->has_file_colours());
  editor_->key(GLFW_KEY_V, {});
  EXPECT_FALSE(editor_->file_colours()) << "no colours to show";
  editor_->set_source(loaded.source);
  ASSERT_TRUE(editor_->has_file_colours());
  EXPECT_TRUE(editor_->file_colours()) << "shown from the start";
  // Free vertices carry the file's colour (at 8 bits a channel), constrained and hovered ones their state's.
  const auto expect_file_colours = [&](const char* when) {
    const std::set<int> fixed_set = fixed();
    const std::map<int, Eigen::Vector3d> handle_set = handles();
    int coloured = 0;
    for (int v = 0; v < mesh_.vertex_count(); ++v) {
      const std::uint32_t f = editor_->flags()[static_cast<std::size_t>(v)];
      if (fixed_set.count(v) || handle_set.count(v) || (f & VERTEX_HOVERED) != 0) {
        EXPECT_EQ(f & VERTEX_COLOURED, 0u) << when << ": vertex " << v;
        continue;
      }
      EXPECT_EQ(f, coloured_flags({colours(v, 0), colours(v, 1), colours(v, 2)})) << when << ": vertex " << v;
      ++coloured;
    }
    EXPECT_GT(coloured, mesh_.vertex_count() / 2) << when;
  };
  expect_file_colours("loaded");
  editor_->key(GLFW_KEY_V, {});
  EXPECT_FALSE(editor_->file_colours());
  for (std::uint32_t f : editor_->flags()) EXPECT_EQ(f & VERTEX_COLOURED, 0u);
  editor_->key(GLFW_KEY_V, {});
  EXPECT_TRUE(editor_->file_colours());
  drag_painted_bar({150, 0});
  ASSERT_TRUE(editor_->wait_solver(60));
  expect_file_colours("painted and dragged");
  // The heat map takes the free vertices while it is on; the file's colours come back after it.
  editor_->key(GLFW_KEY_H, {});
  ASSERT_TRUE(editor_->wait_solver(60));
  const PublishedPose* p = editor_->last_pose();
  ASSERT_NE(p, nullptr);
  ASSERT_EQ(p->rigidity.size(), static_cast<std::size_t>(mesh_.vertex_count()));
  int heat = 0;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const std::uint32_t f = editor_->flags()[static_cast<std::size_t>(v)];
    if ((f & VERTEX_COLOURED) == 0) continue;
    EXPECT_EQ(f, coloured_flags(viridis(p->rigidity[static_cast<std::size_t>(v)] / editor_->rigidity_scale()))) << "vertex " << v;
    ++heat;
  }
  EXPECT_GT(heat, mesh_.vertex_count() / 2);
  editor_->key(GLFW_KEY_H, {});
  expect_file_colours("after the heat map");
  // A source without colours (another file opened into this editor) has none to show.
  editor_->set_source(arap::parse_mesh("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", arap::MeshFormat::obj, "plain.obj").source);
  EXPECT_FALSE(editor_->has_file_colours());
  EXPECT_FALSE(editor_->file_colours());
  for (std::uint32_t f : editor_->flags()) EXPECT_EQ(f & VERTEX_COLOURED, 0u);
}

// Three points left of x = 0, five right of it, one far off: the right side's extra points pair with their
// nearest reflected left point, so a left point's images are all the right points near its reflection.
TEST(MirrorMap, PairsEachVertexWithTheNearestToItsReflectionAndTheDenserSideBack) {
  arap::Positions p(9, 3);
  p << -1, 0, 0, -1, 0.5, 0, -1, 1, 0,                            // 0-2: left
      1, 0, 0, 1, 0.2, 0, 1, 0.5, 0, 1, 0.7, 0, 1, 1, 0,          // 3-7: right
      3, 0, 0;                                                    // 8: nothing near its image
  const MirrorMap m(p, Eigen::Vector3d(2, 0, 0), 0.0, 0.35);  // two left points within reach of 4's and 6's images
  EXPECT_EQ(m.axis(), Eigen::Vector3d::UnitX()) << "normalised";
  const std::vector<int> partner = {3, 5, 7, 0, 0, 1, 1, 2, -1};
  for (int v = 0; v < 9; ++v) EXPECT_EQ(m.partner(v), partner[static_cast<std::size_t>(v)]) << "vertex " << v;
  EXPECT_DOUBLE_EQ(m.matched(), 8.0 / 9.0);
  const auto images = [&](int v) {
    std::vector<int> out;
    m.for_each_image(v, [&](int w) { out.push_back(w); });
    return out;
  };
  EXPECT_EQ(images(0), (std::vector<int>{3, 4}));
  EXPECT_EQ(images(1), (std::vector<int>{5, 6}));
  EXPECT_EQ(images(2), (std::vector<int>{7}));
  EXPECT_EQ(images(4), (std::vector<int>{0}));
  EXPECT_TRUE(images(8).empty());
  // The plane need not pass through the origin.
  const MirrorMap shifted(p, Eigen::Vector3d::UnitX(), 1.0, 0.35);
  EXPECT_EQ(shifted.partner(8), 0) << "(3, 0, 0) reflects to (-1, 0, 0) across x = 1";
  EXPECT_EQ(shifted.reflect(Eigen::Vector3d(3, 2, 1)), Eigen::Vector3d(-1, 2, 1));
  EXPECT_DOUBLE_EQ(shifted.side(Eigen::Vector3d(0.5, 7, 7)), -0.5);
}

// The cactus's arms stand at different heights left and right, and its front and back are alike: the plane
// is the one across z, which pairs more vertices than the view's right axis (x) does.
TEST(MirrorMap, TheEditorMirrorsAcrossTheAxisThatPairsTheMostVertices) {
  const arap::Mesh cactus = arap::load_mesh(arap::test::source_dir() / "assets/cactus.obj").mesh;
  Editor editor(cactus, [](double, double) { return std::optional<PickHit>(); });
  editor.set_mirror(true);
  EXPECT_EQ(editor.mirror_map().axis(), Eigen::Vector3d::UnitZ());
  const Eigen::RowVector3d centre = 0.5 * (cactus.positions.colwise().maxCoeff() + cactus.positions.colwise().minCoeff());
  const MirrorMap across_x(cactus.positions, Eigen::Vector3d::UnitX(), centre.x(), 0.03 * editor.diagonal());
  EXPECT_GT(editor.mirror_map().matched(), across_x.matched() + 0.05);  // 100% against 88%
  EXPECT_DOUBLE_EQ(editor.mirror_map().offset(), centre.z());
}

TEST_F(EditorState, MirrorPaintsBothSidesAndADragMovesTheFarSideByTheMirrorImage) {
  // The bar is exactly symmetric across x = 0: each vertex's image is the vertex at (-x, y, z), found here
  // by its coordinates.
  const auto image_of = [&](int v) {
    for (int w = 0; w < mesh_.vertex_count(); ++w)
      if (mesh_.positions(w, 0) == -mesh_.positions(v, 0) && mesh_.positions(w, 1) == mesh_.positions(v, 1) &&
          mesh_.positions(w, 2) == mesh_.positions(v, 2))
        return w;
    return -1;
  };
  const auto front_at = [&](double x, double y) {
    const double front = mesh_.positions.col(2).maxCoeff();
    int best = -1;
    for (int v = 0; v < mesh_.vertex_count(); ++v)
      if (mesh_.positions(v, 2) == front &&
          (best < 0 || std::hypot(mesh_.positions(v, 0) - x, mesh_.positions(v, 1) - y) <
                           std::hypot(mesh_.positions(best, 0) - x, mesh_.positions(best, 1) - y)))
        best = v;
    return best;
  };
  // Without the mirror, a stroke right of the plane paints that side only.
  stroke(GLFW_KEY_1, line_through(front_at(0.33, 0.2), 6, 2));
  ASSERT_FALSE(fixed().empty());
  for (int v : fixed()) EXPECT_GT(mesh_.positions(v, 0), 0.0) << "vertex " << v;
  editor_->undo();
  ASSERT_TRUE(fixed().empty());

  editor_->key(GLFW_KEY_M, {});
  ASSERT_TRUE(editor_->mirror());
  EXPECT_EQ(editor_->mirror_map().matched(), 1.0);
  for (int v = 0; v < mesh_.vertex_count(); ++v) ASSERT_EQ(editor_->mirror_map().partner(v), image_of(v)) << "vertex " << v;
  const auto expect_symmetric = [&](const std::set<int>& region, const char* what) {
    int left = 0, right = 0;
    for (int v : region) {
      EXPECT_TRUE(region.count(image_of(v))) << what << ": vertex " << v << "'s image";
      left += mesh_.positions(v, 0) < 0, right += mesh_.positions(v, 0) > 0;
    }
    EXPECT_GT(right, 0) << what;
    EXPECT_EQ(left, right) << what;
  };
  stroke(GLFW_KEY_1, line_through(front_at(0.33, 0.2), 6, 2));
  expect_symmetric(fixed(), "fixed");
  const int grab = front_at(0.33, 3.8);
  stroke(GLFW_KEY_2, line_through(front_at(0.17, 3.8), 6, 2));
  const std::map<int, Eigen::Vector3d> painted = handles();
  expect_symmetric(keys(painted), "handles");
  EXPECT_TRUE(std::any_of(painted.begin(), painted.end(), [&](const auto& h) { return mesh_.positions(h.first, 0) == 0.0; }))
      << "the stroke reaches the plane";
  EXPECT_TRUE(painted.count(grab));
  ASSERT_TRUE(editor_->wait_solver(60));

  // A drag of the right side right and up: that side follows the cursor, the left side moves by the mirror
  // image (left and up), and the plane's vertices only up.
  const Eigen::Vector2d start = pixel_of(grab);
  press(start);
  drag_to(start, start + Eigen::Vector2d(60, -40));
  const std::map<int, Eigen::Vector3d> moved = handles();
  const Eigen::Vector3d d = moved.at(grab) - painted.at(grab);
  EXPECT_GT(d.x(), 0.1);
  EXPECT_GT(d.y(), 0.1);
  for (const auto& [v, target] : moved) {
    const double x = mesh_.positions(v, 0);
    const Eigen::Vector3d expected = x > 0 ? d : x < 0 ? Eigen::Vector3d(-d.x(), d.y(), d.z()) : Eigen::Vector3d(0, d.y(), d.z());
    EXPECT_LT((target - painted.at(v) - expected).norm(), 1e-9) << "vertex " << v << " at x = " << x;
  }
  // An alt-drag turns the far side by the mirror image of the turn: the targets stay symmetric.
  const TurnGrip g = turn_grip(moved);
  const Eigen::Vector2d from = g.centre + g.offset;
  press(from, MouseButton::left, Mods{false, false, true});
  drag_to(from, g.centre + Eigen::Vector2d(-g.offset.y(), g.offset.x()));
  const std::map<int, Eigen::Vector3d> turned = handles();
  double turned_by = 0;
  for (const auto& [v, target] : turned) {
    const Eigen::Vector3d image = turned.at(image_of(v));
    EXPECT_LT((target - Eigen::Vector3d(-image.x(), image.y(), image.z())).norm(), 1e-9) << "vertex " << v;
    turned_by = std::max(turned_by, (target - moved.at(v)).norm());
  }
  EXPECT_GT(turned_by, 0.1) << "the group turned";
  // The plane is normal to the view's right axis, whatever the up axis.
  editor_->set_view_up(parse_up_axis("+x"));
  const glm::dvec3 right = editor_->view_up().right;
  EXPECT_EQ(editor_->mirror_map().axis(), Eigen::Vector3d(right.x, right.y, right.z));
  EXPECT_NE(std::abs(right.x), 1.0);
  editor_->set_view_up(parse_up_axis("+y"));
  EXPECT_EQ(editor_->mirror_map().axis(), Eigen::Vector3d::UnitX());
  // With the mirror off again, a drag moves the whole group by one offset.
  editor_->key(GLFW_KEY_M, {});
  EXPECT_FALSE(editor_->mirror());
  press(pixel_of(grab));
  drag_to(pixel_of(grab), pixel_of(grab) + Eigen::Vector2d(0, 30));
  const std::map<int, Eigen::Vector3d> rigid = handles();
  const Eigen::Vector3d shift = rigid.at(grab) - turned.at(grab);
  EXPECT_GT(shift.norm(), 0.05);
  for (const auto& [v, target] : rigid) EXPECT_LT((target - turned.at(v) - shift).norm(), 1e-9) << "vertex " << v;
}

TEST_F(EditorState, AltDragTurnsTheGroupByTheCursorsAngle) {
  const int top = paint_bar();
  const std::map<int, Eigen::Vector3d> before = handles();
  const test::Pinhole cam = model();
  // Press on the handle vertex in view farthest from the centroid's pixel, then carry the cursor 60
  // degrees around that pixel (clockwise on a screen whose y points down).
  const auto [centroid, c, offset] = turn_grip(before);
  ASSERT_GT(offset.norm(), 5.0);
  (void)top;
  const double turn = M_PI / 3;
  Mods alt;
  alt.alt = true;
  press(c + offset, MouseButton::left, alt);
  for (int k = 1; k <= 10; ++k) {
    const Eigen::Vector2d p = c + Eigen::Rotation2Dd(turn * k / 10) * offset;
    editor_->mouse_move(p.x(), p.y());
  }
  editor_->mouse_button(MouseButton::left, false, {});
  // Clockwise as seen from the eye is a right-handed turn about the viewing direction (up goes to right).
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(turn, cam.forward).toRotationMatrix();
  ASSERT_LT((Eigen::AngleAxisd(M_PI / 2, cam.forward) * cam.up - cam.right).norm(), 1e-12);
  const std::map<int, Eigen::Vector3d> after = handles();
  ASSERT_EQ(after.size(), before.size());
  for (const auto& [v, t] : after)
    EXPECT_LT((t - centroid - expected * (before.at(v) - centroid)).norm(), 1e-6) << "vertex " << v;
}

// X, Y or Z mid-drag locks the move to that world axis, at once and for the rest of the drag; the same key
// frees it. The cursor carried to where the axis projects takes the handle to that point of the axis.
TEST_F(EditorState, XYOrZMidDragLocksTheMoveToThatWorldAxis) {
  const int top = paint_bar();
  const std::map<int, Eigen::Vector3d> before = handles();
  const test::Pinhole cam = model();
  const Eigen::Vector2d start = pixel_of(top);
  const std::optional<PickHit> grab = pick(start.x(), start.y());
  ASSERT_TRUE(grab);
  const Eigen::Vector3d g = eigen(grab->position);
  const auto moved_by = [&](const Eigen::Vector3d& expected, const char* what) {
    const std::map<int, Eigen::Vector3d> now = handles();
    for (const auto& [v, t] : now)
      ASSERT_LT((t - before.at(v) - expected).norm(), 1e-9) << what << ": vertex " << v << " at " << (t - before.at(v)).transpose();
  };
  press(start);
  const Eigen::Vector2d aside = start + Eigen::Vector2d(40, 30);
  editor_->mouse_move(aside.x(), aside.y());
  ASSERT_EQ(editor_->axis_lock(), -1);
  editor_->key(GLFW_KEY_X, {});
  ASSERT_EQ(editor_->axis_lock(), 0);
  ASSERT_TRUE(editor_->axis_line());
  for (const auto& [v, t] : handles()) {
    EXPECT_EQ(t.y(), before.at(v).y()) << "the lock applies at once: only x moves";
    EXPECT_EQ(t.z(), before.at(v).z());
    EXPECT_GT(t.x(), before.at(v).x() + 0.05) << "the cursor is 40 px right";
  }
  const Eigen::Vector2d on_x = cam.pixel(g + Eigen::Vector3d(0.7, 0, 0));
  editor_->mouse_move(on_x.x(), on_x.y() + 25);  // off the projected axis: still along x
  for (const auto& [v, t] : handles()) EXPECT_EQ(t.y(), before.at(v).y());
  editor_->mouse_move(on_x.x(), on_x.y());
  moved_by({0.7, 0, 0}, "x locked");

  editor_->key(GLFW_KEY_Y, {});  // another axis replaces the lock
  ASSERT_EQ(editor_->axis_lock(), 1);
  const Eigen::Vector2d on_y = cam.pixel(g + Eigen::Vector3d(0, -0.9, 0));
  editor_->mouse_move(on_y.x(), on_y.y());
  moved_by({0, -0.9, 0}, "y locked");

  editor_->key(GLFW_KEY_Y, {});  // freed: the plane facing the camera again (z = the grab's)
  EXPECT_EQ(editor_->axis_lock(), -1);
  EXPECT_FALSE(editor_->axis_line());
  const Eigen::Vector2d free_at = cam.pixel(g + Eigen::Vector3d(0.4, 0.5, 0));
  editor_->mouse_move(free_at.x(), free_at.y());
  moved_by({0.4, 0.5, 0}, "free");
  editor_->key(GLFW_KEY_X, {});
  editor_->mouse_button(MouseButton::left, false, {});
  EXPECT_EQ(editor_->axis_lock(), -1) << "a release ends the lock";
  editor_->key(GLFW_KEY_Z, {});
  EXPECT_EQ(editor_->axis_lock(), -1) << "outside a drag the keys lock nothing";
}

// Locked mid-turn, alt-drag turns the group about the world axis through its centroid.
TEST_F(EditorState, AnAxisLockedTurnIsAboutThatWorldAxis) {
  paint_bar();
  const std::map<int, Eigen::Vector3d> before = handles();
  const test::Pinhole cam = model();
  const auto [centroid, c, offset] = turn_grip(before);
  ASSERT_GT(offset.norm(), 5.0);
  Mods alt;
  alt.alt = true;
  press(c + offset, MouseButton::left, alt);
  editor_->key(GLFW_KEY_Y, {});
  for (int k = 1; k <= 10; ++k) {
    const Eigen::Vector2d p = c + Eigen::Rotation2Dd(M_PI / 4 * k / 10) * offset;
    editor_->mouse_move(p.x(), p.y());
  }
  double turned = 0;
  for (const auto& [v, t] : handles()) {
    const Eigen::Vector3d was = before.at(v) - centroid, is = t - centroid;
    EXPECT_NEAR(is.y(), was.y(), 1e-12) << "vertex " << v << ": a turn about y keeps y";
    EXPECT_NEAR(std::hypot(is.x(), is.z()), std::hypot(was.x(), was.z()), 1e-12) << "and the distance from the axis";
    turned = std::max(turned, (is - was).norm());
  }
  EXPECT_GT(turned, 0.1);
  editor_->key(GLFW_KEY_Z, {});  // seen end-on from the default camera: the view axis's turn, the same sense
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(M_PI / 4, cam.forward).toRotationMatrix();
  for (const auto& [v, t] : handles())
    EXPECT_LT((t - centroid - expected * (before.at(v) - centroid)).norm(), 1e-9) << "vertex " << v;
  editor_->mouse_button(MouseButton::left, false, {});
}

TEST_F(EditorState, EraseFreesOnlyTheVerticesUnderTheBrush) {
  stroke(GLFW_KEY_1, line_through(front_vertex(0.5), 60));
  const std::set<int> painted = fixed();
  ASSERT_GT(painted.size(), 10u);
  const std::vector<Eigen::Vector2d> eraser = stroke(GLFW_KEY_3, {pixel_of(front_vertex(0.5)) + Eigen::Vector2d(-50, 0)});
  const std::set<int> left = fixed();
  EXPECT_LT(left.size(), painted.size());
  EXPECT_GT(left.size(), 0u);
  for (int v : painted) {
    const bool under = distance_to(pixel_of(v), eraser) <= editor_->brush_radius + 1e-6;
    if (!under) {
      EXPECT_TRUE(left.count(v)) << "vertex " << v << " was erased away from the brush";
    }
  }
  for (int v : left) EXPECT_TRUE(painted.count(v));
}

TEST_F(EditorState, HandleGroupsAreDraggedOneAtATime) {
  const int top = paint_bar();
  const std::map<int, Eigen::Vector3d> first = handles();
  editor_->key(GLFW_KEY_N, {});
  EXPECT_EQ(editor_->handle_groups(), 2);
  const int middle = front_vertex(2.0);
  stroke(GLFW_KEY_2, line_through(middle, 10, 2));
  const std::map<int, Eigen::Vector3d> both = handles();
  ASSERT_GT(both.size(), first.size());
  ASSERT_TRUE(editor_->wait_solver(60));
  // Drag the second group: the first stays where it is.
  const Eigen::Vector2d start = pixel_of(middle);
  press(start);
  drag_to(start, start + Eigen::Vector2d(-80, 0));
  const std::map<int, Eigen::Vector3d> after = handles();
  for (const auto& [v, t] : after) {
    if (first.count(v)) EXPECT_EQ(t, first.at(v)) << "group 0 vertex " << v << " moved with group 1";
    else EXPECT_LT((t - both.at(v)).dot(model().right), -0.1) << "group 1 vertex " << v << " did not follow the cursor left";
  }
  // And dragging the first group leaves the second.
  const std::map<int, Eigen::Vector3d> second = handles();
  const Eigen::Vector2d top_px = pixel_of(top);
  press(top_px);
  drag_to(top_px, top_px + Eigen::Vector2d(0, -50));
  for (const auto& [v, t] : handles()) {
    if (!first.count(v)) {
      EXPECT_EQ(t, second.at(v)) << "group 1 vertex " << v << " moved with group 0";
    }
  }
}

// The panel's typed offset moves the current group so that its mean displacement from rest is exactly
// that, keeping a turn it was given and the other group; one undo step takes it back.
TEST_F(EditorState, ATypedOffsetTranslatesTheGroupExactly) {
  paint_bar();
  const std::map<int, Eigen::Vector3d> first = handles();
  editor_->key(GLFW_KEY_N, {});
  EXPECT_FALSE(editor_->group_offset(1)) << "the new group has no vertices yet";
  editor_->set_group_offset(1, {1, 2, 3});
  EXPECT_EQ(handles(), first) << "an empty group moves nothing";
  stroke(GLFW_KEY_2, line_through(front_vertex(2.0), 10, 2));
  const std::map<int, Eigen::Vector3d> both = handles();
  // Turn group 0 a little, so that the offset has a rotation to keep.
  const auto [centroid, c, offset] = turn_grip(first);
  Mods alt;
  alt.alt = true;
  press(c + offset, MouseButton::left, alt);
  const Eigen::Vector2d turned = c + Eigen::Rotation2Dd(0.3) * offset;
  editor_->mouse_move(turned.x(), turned.y());
  editor_->mouse_button(MouseButton::left, false, {});
  const std::map<int, Eigen::Vector3d> before = handles();
  ASSERT_NE(before, both);

  editor_->set_group_offset(0, {0.25, -0.5, 0.125});
  ASSERT_TRUE(editor_->group_offset(0));
  EXPECT_LT((*editor_->group_offset(0) - Eigen::Vector3d(0.25, -0.5, 0.125)).norm(), 1e-12);
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (const auto& [v, t] : handles()) {
    if (!first.count(v)) {
      EXPECT_EQ(t, before.at(v)) << "group 1 vertex " << v << " moved";
      continue;
    }
    if (shift.isZero()) shift = t - before.at(v);
    EXPECT_LT((t - before.at(v) - shift).norm(), 1e-12) << "vertex " << v << ": one translation for the whole group";
  }
  Eigen::Vector3d mean_rest = Eigen::Vector3d::Zero(), mean_target = Eigen::Vector3d::Zero();
  for (const auto& [v, t] : handles())
    if (first.count(v)) mean_rest += mesh_.positions.row(v).transpose(), mean_target += t;
  EXPECT_LT(((mean_target - mean_rest) / static_cast<double>(first.size()) - Eigen::Vector3d(0.25, -0.5, 0.125)).norm(), 1e-12);
  editor_->set_group_offset(0, {std::nan(""), 0, 0});
  EXPECT_LT((*editor_->group_offset(0) - Eigen::Vector3d(0.25, -0.5, 0.125)).norm(), 1e-12) << "NaN is ignored";

  ASSERT_TRUE(editor_->wait_solver(60));
  const PublishedPose* p = editor_->last_pose();
  ASSERT_NE(p, nullptr);
  for (const auto& [v, t] : handles()) EXPECT_LT((p->exact.row(v).transpose() - t).norm(), 1e-9) << "the solve reaches the targets";
  ASSERT_TRUE(editor_->undo());
  EXPECT_EQ(handles(), before) << "one undo step";
}

// The panel's typed turn: a quarter turn about y through the group's centroid takes (x, y, z) about it to
// (z, y, -x), right-handed, in three steps of 30 degrees, each solved before the next; one undo step;
// nothing for a bad axis, NaN, more than ten whole turns (1e300 degrees would be steps past counting) or an
// empty group.
TEST_F(EditorState, ATypedTurnIsAboutAWorldAxisThroughTheGroupsCentroidInSteps) {
  paint_bar();
  ASSERT_TRUE(editor_->wait_solver(60));
  const std::map<int, Eigen::Vector3d> before = handles();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& [v, t] : before) centroid += t / static_cast<double>(before.size());
  const auto turned_by = [&](double degrees) {
    const double a = degrees * M_PI / 180;
    std::map<int, Eigen::Vector3d> out;
    for (const auto& [v, t] : before) {
      const Eigen::Vector3d d = t - centroid;
      out[v] = centroid + Eigen::Vector3d(std::cos(a) * d.x() + std::sin(a) * d.z(), d.y(), -std::sin(a) * d.x() + std::cos(a) * d.z());
    }
    return out;
  };
  const auto expect_near = [&](const std::map<int, Eigen::Vector3d>& expected, const char* what) {
    const std::map<int, Eigen::Vector3d> now = handles();
    ASSERT_EQ(now.size(), expected.size());
    for (const auto& [v, t] : expected) EXPECT_LT((now.at(v) - t).norm(), 1e-12) << what << ", vertex " << v;
  };
  editor_->turn_group(0, 1, 90);
  ASSERT_TRUE(editor_->turn_progress());
  EXPECT_EQ(*editor_->turn_progress(), (std::pair{1, 3}));
  expect_near(turned_by(30), "the first step");
  ASSERT_TRUE(editor_->wait_solver(60));
  EXPECT_FALSE(editor_->turn_progress());
  expect_near(turned_by(90), "the whole turn");
  const std::map<int, Eigen::Vector3d> turned = handles();
  for (const auto& [axis, degrees] : {std::pair{3, 10.0}, std::pair{-1, 10.0}, std::pair{0, std::nan("")}, std::pair{0, 1e300},
                                      std::pair{0, -3601.0}, std::pair{0, HUGE_VAL}}) {
    editor_->turn_group(0, axis, degrees);
    EXPECT_EQ(handles(), turned) << axis << " " << degrees;
  }
  editor_->key(GLFW_KEY_N, {});
  editor_->turn_group(1, 0, 45);
  EXPECT_EQ(handles(), turned) << "an empty group";
  ASSERT_TRUE(editor_->undo());
  EXPECT_EQ(handles(), before) << "one undo step";

  // Another edit during a stepped turn completes it first.
  editor_->turn_group(0, 1, -60);
  EXPECT_EQ(*editor_->turn_progress(), (std::pair{1, 2}));
  editor_->set_group_offset(0, *editor_->group_offset(0));
  EXPECT_FALSE(editor_->turn_progress());
  expect_near(turned_by(-60), "completed at once");
}

// A half turn of the bar's top, typed: taken in steps, the bar twists evenly (its middle ring turns by half as
// much and keeps its height), where a solve of the whole turn at once crumples it.
TEST_F(EditorState, ATypedHalfTurnTwistsTheBar) {
  arap::Constraints c;
  std::vector<int> middle;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    if (mesh_.positions(v, 1) < 0.01) c.fixed.push_back(v);
    if (mesh_.positions(v, 1) > 3.99) c.handles.push_back({v, mesh_.positions.row(v).transpose()});
    if (std::abs(mesh_.positions(v, 1) - 2) < 0.05) middle.push_back(v);
  }
  editor_->set_constraints(c);
  ASSERT_TRUE(editor_->wait_solver(60));
  editor_->turn_group(0, 1, 180);
  ASSERT_TRUE(editor_->wait_solver(120));
  const PublishedPose* p = editor_->last_pose();
  ASSERT_NE(p, nullptr);
  double mean = 0;
  for (int v : middle) {
    const Eigen::RowVector3d from = mesh_.positions.row(v), to = p->exact.row(v);
    mean += std::remainder(std::atan2(from.z(), from.x()) - std::atan2(to.z(), to.x()), 2 * M_PI) * 180 / M_PI / middle.size();
    EXPECT_LT(std::abs(to.y() - 2), 0.05) << "middle vertex " << v << " left its height";
  }
  EXPECT_NEAR(mean, 90, 2) << "the middle ring turned by half the top's turn";
}

// Two painted handle groups, saved and loaded back, are still two: a drag of one leaves the other's targets
// alone. A file's group numbers need not be 0, 1, ...: the editor's groups follow their order.
TEST_F(EditorState, SavedConstraintsKeepTheirHandleGroups) {
  paint_bar();
  const std::map<int, Eigen::Vector3d> first = handles();
  editor_->key(GLFW_KEY_N, {});
  const int middle = front_vertex(2.0);
  stroke(GLFW_KEY_2, line_through(middle, 10, 2));
  const arap::Constraints painted = editor_->constraints();
  for (const auto& h : painted.handles) EXPECT_EQ(h.group, first.count(h.vertex) ? 0 : 1) << "vertex " << h.vertex;
  const auto path = arap::test::scratch_dir() / "two-groups.json";
  arap::save_constraints(path, painted);
  editor_->clear_constraints();
  editor_->set_constraints(arap::load_constraints(path, mesh_.positions));
  EXPECT_EQ(editor_->handle_groups(), 2);
  const arap::Constraints loaded = editor_->constraints();
  ASSERT_EQ(loaded.handles.size(), painted.handles.size());
  for (std::size_t h = 0; h < loaded.handles.size(); ++h) {
    EXPECT_EQ(loaded.handles[h].vertex, painted.handles[h].vertex);
    EXPECT_EQ(loaded.handles[h].group, painted.handles[h].group);
  }

  ASSERT_TRUE(editor_->wait_solver(60));
  const std::map<int, Eigen::Vector3d> before = handles();
  const Eigen::Vector2d start = pixel_of(middle);
  press(start);
  drag_to(start, start + Eigen::Vector2d(60, 0));
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (const auto& [v, t] : handles()) {
    if (first.count(v)) {
      EXPECT_EQ(t, before.at(v)) << "group 0 vertex " << v << " moved with group 1";
      continue;
    }
    if (shift.isZero()) shift = t - before.at(v);
    EXPECT_LT((t - before.at(v) - shift).norm(), 1e-12) << "vertex " << v;
  }
  EXPECT_GT(shift.norm(), 0.1) << "group 1 moved";

  editor_->set_constraints(arap::parse_constraints(
      R"({"handles": [{"vertex": 5, "position": [0, 0, 0], "group": 7}, {"vertex": 6, "position": [0, 0, 0], "group": 3}]})",
      mesh_.positions, "sparse.json"));
  EXPECT_EQ(editor_->handle_groups(), 2);
  for (const auto& h : editor_->constraints().handles) EXPECT_EQ(h.group, h.vertex == 5 ? 1 : 0) << "vertex " << h.vertex;
}

// A press a few pixels off a handle at the silhouette, where the ray passes the mesh by, grabs it; with no
// pick radius the same press orbits. A handle hidden behind the front face is not grabbed through it.
TEST_F(EditorState, APressNearAVisibleHandleGrabsItAndNotAHiddenOne) {
  const arap::Positions p = pose();
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  for (int v = 0; v < mesh_.vertex_count(); ++v) centre += pixel_of(v);
  centre /= mesh_.vertex_count();
  int tip = 0, hidden = -1;
  const double back = mesh_.positions.col(2).minCoeff();
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const Eigen::Vector2d px = pixel_of(v);
    if (px.x() - px.y() > pixel_of(tip).x() - pixel_of(tip).y()) tip = v;  // the top right corner on screen
    if (mesh_.positions(v, 2) == back && (hidden < 0 || (px - centre).norm() < (pixel_of(hidden) - centre).norm()))
      hidden = v;
  }
  arap::Constraints c;
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (mesh_.positions(v, 1) < mesh_.positions.col(1).minCoeff() + 0.2) c.fixed.push_back(v);
  c.handles = {{tip, p.row(tip).transpose()}, {hidden, p.row(hidden).transpose()}};
  editor_->set_constraints(c);
  ASSERT_TRUE(editor_->wait_solver(60));

  const Eigen::Vector2d off = pixel_of(tip) + 4.0 * (pixel_of(tip) - centre).normalized();
  ASSERT_FALSE(pick(off.x(), off.y())) << "the press must be where the ray misses the bar";
  const Eigen::Vector3d eye = eigen(editor_->camera().eye);
  editor_->pick_radius = 0;
  press(off);
  drag_to(off, off + Eigen::Vector2d(40, 0));
  EXPECT_EQ(handles().at(tip), p.row(tip).transpose()) << "without a pick radius the press orbits";
  EXPECT_NE(eigen(editor_->camera().eye), eye);
  editor_->frame_mesh();
  editor_->pick_radius = 6;
  ASSERT_FALSE(pick(off.x(), off.y()));
  const Eigen::Vector3d framed = eigen(editor_->camera().eye);
  press(off);
  drag_to(off, off + Eigen::Vector2d(40, 0));
  EXPECT_GT((handles().at(tip) - p.row(tip).transpose()).norm(), 0.05) << "the press near the tip grabs its handle";
  EXPECT_EQ(eigen(editor_->camera().eye), framed) << "and does not orbit";

  // The hidden handle projects inside the front face, where the ray hits a free vertex.
  const Eigen::Vector2d behind = pixel_of(hidden);
  const std::optional<PickHit> front = pick(behind.x(), behind.y());
  ASSERT_TRUE(front);
  ASSERT_GT(mesh_.positions(front->vertex, 2), back);
  const Eigen::Vector3d before = handles().at(hidden);
  press(behind);
  drag_to(behind, behind + Eigen::Vector2d(40, 0));
  EXPECT_EQ(handles().at(hidden), before) << "a hidden handle is not grabbed through the surface";
  EXPECT_NE(eigen(editor_->camera().eye), framed) << "the press orbits instead";
}

// Off the mesh, a handle within the radius whose own pixel shows another surface in front of it is hidden:
// two plates, the back one's corner just inside the front one's outline; a press just outside that outline
// orbits rather than grab the corner through the front plate.
TEST_F(EditorState, APressOffTheMeshDoesNotGrabAHandleHiddenAtItsOwnPixel) {
  arap::Mesh plates;
  plates.positions.resize(8, 3);
  plates.triangles.resize(4, 3);
  for (int k = 0; k < 2; ++k) {
    const double z = k == 0 ? 0.0 : -0.2;
    plates.positions.middleRows(4 * k, 4) << -1, -1, z, 1, -1, z, 1, 1, z, -1, 1, z;
    plates.triangles.middleRows(2 * k, 2) << 4 * k, 4 * k + 1, 4 * k + 2, 4 * k, 4 * k + 2, 4 * k + 3;
  }
  mesh_ = plates;
  editor_ = std::make_unique<Editor>(mesh_, [this](double x, double y) { return pick(x, y); });
  editor_->set_viewport(width, height);
  editor_->pick_radius = 30;
  const int corner = 6, front_corner = 2;  // (1, 1) on the back plate and on the front one
  arap::Constraints c;
  c.fixed = {0, 1, 2, 3, 4};
  c.handles = {{corner, plates.positions.row(corner).transpose()}};
  editor_->set_constraints(c);
  ASSERT_TRUE(editor_->wait_solver(60));
  const Eigen::Vector2d centre = 0.5 * (pixel_of(0) + pixel_of(2));
  const Eigen::Vector2d off = pixel_of(front_corner) + 5.0 * (pixel_of(front_corner) - centre).normalized();
  ASSERT_FALSE(pick(off.x(), off.y())) << "the press is off the mesh";
  ASSERT_LT((pixel_of(corner) - off).norm(), editor_->pick_radius) << "and the corner is within the radius";
  const std::optional<PickHit> front = pick(pixel_of(corner).x(), pixel_of(corner).y());
  ASSERT_TRUE(front);
  ASSERT_NEAR(front->position.z, 0.0, 1e-6) << "the front plate (z 0, the back one's -0.2) covers the corner's pixel";
  const Eigen::Vector3d eye = eigen(editor_->camera().eye);
  press(off);
  drag_to(off, off + Eigen::Vector2d(40, 0));
  EXPECT_EQ(handles().at(corner), plates.positions.row(corner).transpose()) << "the hidden corner is not grabbed";
  EXPECT_NE(eigen(editor_->camera().eye), eye) << "the press orbits";
}

// An export that fails (a missing folder) is an error naming the path, and the constraints, the pose
// and the undo history stay as they were.
TEST_F(EditorState, AFailedExportKeepsTheEditsAndTheHistory) {
  drag_painted_bar({80, 0});
  ASSERT_TRUE(editor_->wait_solver(60));
  const arap::Constraints c = editor_->constraints();
  const arap::Positions shown = pose();
  const std::string path = (arap::test::scratch_dir() / "no/such/folder/pose.obj").string();
  try {
    editor_->export_pose(path);
    FAIL() << "the export should fail";
  } catch (const arap::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": cannot write: No such file or directory"), std::string::npos) << e.what();
  }
  EXPECT_EQ(editor_->constraints().fixed, c.fixed);
  EXPECT_EQ(handles().size(), c.handles.size());
  EXPECT_TRUE((pose().array() == shown.array()).all());
  ASSERT_TRUE(editor_->undo()) << "the drag is still in the history";
  ASSERT_TRUE(editor_->wait_solver(60));
  EXPECT_GT((pose() - shown).rowwise().norm().maxCoeff(), 0.05);
  ASSERT_TRUE(editor_->redo());
  EXPECT_TRUE((pose().array() == shown.array()).all());
}

// The recovery file keeps the whole session: roles with their groups, targets, the pose and the solver
// settings; a new editor restores it exactly, and a file that does not fit is refused by name.
TEST_F(EditorState, TheRecoveryFileRestoresTheWholeSession) {
  const int top = paint_bar();
  editor_->key(GLFW_KEY_N, {});  // a second handle group
  stroke(GLFW_KEY_2, line_through(front_vertex(2.0), 6, 2));
  arap::SolverOptions o = editor_->solver_options();
  o.acceleration = arap::Acceleration::newton;
  o.weights = arap::Weights::cotangent_clamped;
  o.tolerance = 3e-7;
  o.history = 7;
  editor_->set_solver_options(o);
  const Eigen::Vector2d start = pixel_of(top);
  press(start);
  drag_to(start, start + Eigen::Vector2d(60, 10));
  ASSERT_TRUE(editor_->wait_solver(60));
  const EditSession saved = editor_->session();
  ASSERT_EQ(saved.groups, 2);
  const auto path = arap::test::scratch_dir() / "recovery/session.json";
  save_recovery(path, {"/some/mesh.obj", "2026-12-17T18:00:00Z", saved}, mesh_.triangles);
  const Recovery loaded = load_recovery(path);
  EXPECT_EQ(loaded.mesh, "/some/mesh.obj");
  Editor fresh(mesh_, [](double, double) { return std::nullopt; });
  fresh.restore_session(loaded.session);
  const EditSession back = fresh.session();
  EXPECT_EQ(back.role, saved.role);
  EXPECT_EQ(back.groups, 2);
  EXPECT_TRUE((back.pose.array() == saved.pose.array()).all());
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (saved.role[static_cast<std::size_t>(v)] >= 2) {
      EXPECT_EQ(back.target.row(v), saved.target.row(v));
    }
  EXPECT_EQ(back.options.acceleration, arap::Acceleration::newton);
  EXPECT_EQ(back.options.weights, arap::Weights::cotangent_clamped);
  EXPECT_EQ(back.options.tolerance, 3e-7);
  EXPECT_EQ(back.options.history, 7);
  // A session of another mesh is refused and changes nothing.
  const arap::Mesh other = arap::make_grid(3);
  Editor small(other, [](double, double) { return std::nullopt; });
  EXPECT_THROW(small.restore_session(loaded.session), arap::Error);
  EXPECT_TRUE(small.constraints().fixed.empty());
  std::filesystem::remove(pose_path_of(path));
  try {
    load_recovery(path);
    FAIL() << "a recovery file without its pose loads";
  } catch (const arap::Error& e) {
    EXPECT_NE(std::string(e.what()).find("session.pose.ply: cannot open"), std::string::npos) << e.what();
  }
}

TEST_F(EditorState, AnExportSaysWhetherItKeptTheFileOrWhatItLeftOut) {
  const auto dir = arap::test::scratch_dir() / "export-note";
  std::filesystem::create_directories(dir);
  const arap::LoadedMesh square = arap::parse_mesh(
      "mtllib paper.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n",
      arap::MeshFormat::obj, (dir / "square.obj").string());
  Editor ed(square.mesh, [](double, double) { return std::nullopt; });
  ed.set_source(square.source);
  EXPECT_EQ(ed.export_pose((dir / "a.obj").string()), "wrote " + (dir / "a.obj").string() + ": " + square.source->name +
                                                         " with the vertices moved");
  const std::string off = ed.export_pose((dir / "a.off").string());
  EXPECT_EQ(off, "wrote " + (dir / "a.off").string() + " (positions and triangles: " + square.source->name +
                     "'s material libraries, texture coordinates and polygons of 4 or more corners are not in it; export as "
                     ".obj to keep them)");
}

TEST_F(EditorState, TheAutosaveKeepsTheUpAxisAndSavesWhenOnlyItChanges) {
  const auto path = arap::test::scratch_dir() / "recovery/up.json";
  Autosave autosave(path, std::chrono::milliseconds(0));
  autosave.update(*editor_, "/some/mesh.obj");
  autosave.finish();
  EXPECT_EQ(load_recovery(path).up, "+y");
  autosave.update(*editor_, "/some/mesh.obj");
  autosave.finish();
  EXPECT_EQ(autosave.saves(), 1) << "nothing changed: no save";
  editor_->set_view_up(parse_up_axis("-z"));
  autosave.update(*editor_, "/some/mesh.obj");
  autosave.finish();
  EXPECT_EQ(autosave.saves(), 2) << "the up axis alone changed";
  EXPECT_EQ(load_recovery(path).up, "-z");
  // A file from before the field reads +y; a bad axis is refused with the field named.
  nlohmann::json doc = nlohmann::json::parse(arap::test::read_file(path));
  doc.erase("view");
  arap::test::write_file("recovery/up.json", doc.dump());
  EXPECT_EQ(load_recovery(path).up, "+y");
  doc["view"] = {{"up", "w"}};
  arap::test::write_file("recovery/up.json", doc.dump());
  try {
    load_recovery(path);
    FAIL() << "an up axis of w loads";
  } catch (const arap::Error& e) {
    EXPECT_NE(std::string(e.what()).find("up.json: view.up: up axis 'w'"), std::string::npos) << e.what();
  }
}

TEST_F(EditorState, OrbitTurnsTheViewWithTheMouse) {
  const test::Pinhole rest = model();
  const Eigen::Vector3d target = eigen(editor_->camera().target);
  // A point in front of the target, between it and the eye: dragged right, it moves right on screen;
  // dragged down, it moves down (the surface follows the mouse).
  const Eigen::Vector3d front = target + 0.3 * (rest.eye - target);
  ASSERT_NEAR(rest.pixel(front).x(), width / 2.0, 1e-9);
  press({5, 5});  // empty space
  drag_to({5, 5}, {105, 5});
  test::Pinhole cam = model();
  EXPECT_NEAR((cam.eye - target).norm(), (rest.eye - target).norm(), 1e-9) << "orbits at a fixed distance";
  EXPECT_EQ(eigen(editor_->camera().target), target);
  EXPECT_NEAR(cam.eye.y(), rest.eye.y(), 1e-9) << "a horizontal drag turns about the vertical";
  EXPECT_GT(cam.pixel(front).x(), width / 2.0 + 5);
  const double y_before = cam.pixel(front).y();
  press({5, 5});
  drag_to({5, 5}, {5, 65});
  cam = model();
  EXPECT_GT(cam.eye.y(), rest.eye.y()) << "dragging down looks from above";
  EXPECT_GT(cam.pixel(front).y(), y_before + 5);
}

TEST_F(EditorState, PanCarriesThePictureWithTheMouse) {
  const Eigen::Vector3d target = eigen(editor_->camera().target);
  ASSERT_LT((model().pixel(target) - Eigen::Vector2d(width / 2.0, height / 2.0)).norm(), 1e-9);
  press({400, 300}, MouseButton::right);
  drag_to({400, 300}, {440, 330}, MouseButton::right);
  EXPECT_LT((model().pixel(target) - Eigen::Vector2d(440, 330)).norm(), 0.05) << "the point under the cursor stays under it";
  Mods shift;
  shift.shift = true;
  press({440, 330}, MouseButton::left, shift);
  drag_to({440, 330}, {420, 300});
  EXPECT_LT((model().pixel(target) - Eigen::Vector2d(420, 300)).norm(), 0.05) << "shift + left-drag pans too";
}

TEST_F(EditorState, WheelZoomsTowardsTheTargetAndFrameRestores) {
  const test::Pinhole rest = model();
  const Eigen::Vector3d target = eigen(editor_->camera().target);
  const Eigen::Vector3d corner = mesh_.positions.row(0).transpose();
  const double spread = (rest.pixel(corner) - Eigen::Vector2d(width / 2.0, height / 2.0)).norm();
  editor_->scroll(2);
  const test::Pinhole near = model();
  EXPECT_LT((near.eye - target).norm(), (rest.eye - target).norm()) << "wheel up moves closer";
  EXPECT_LT((near.forward - rest.forward).norm(), 1e-12) << "along the viewing direction";
  EXPECT_GT((near.pixel(corner) - Eigen::Vector2d(width / 2.0, height / 2.0)).norm(), spread * 1.1) << "the mesh looks larger";
  editor_->scroll(-2);
  EXPECT_LT((model().eye - rest.eye).norm(), 1e-9 * rest.eye.norm()) << "wheel down undoes it";
  // After orbit, pan and zoom, F frames the mesh as the default camera does.
  press({5, 5});
  drag_to({5, 5}, {60, 40});
  editor_->scroll(3);
  editor_->key(GLFW_KEY_F, {});
  const test::Pinhole framed = model(), documented = test::Pinhole::default_for(mesh_.positions, width, height);
  EXPECT_LT((framed.eye - documented.eye).norm(), 1e-9);
  EXPECT_LT((framed.forward - documented.forward).norm(), 1e-12);
}

TEST_F(EditorState, WheelZoomsByTheSameFactorInAnyUnits) {
  // The zoom's limits are relative to the mesh: absolute ones (1e-6 to 1e9) put the camera inside a mesh
  // measured in micrometres or held it far from one in nanometres.
  for (const double scale : {1e12, 1e-9}) {
    arap::Mesh m = mesh_;
    m.positions *= scale;
    Editor editor(m, [](double, double) { return std::optional<PickHit>(); });
    editor.set_viewport(width, height);
    const double before = glm::length(editor.camera().eye - editor.camera().target);
    editor.scroll(2);
    EXPECT_NEAR(glm::length(editor.camera().eye - editor.camera().target) / before, 0.81, 1e-9) << "scale " << scale;
  }
}

TEST(Camera, ParseJudgesDirectionsInTheCameraOwnUnits) {
  // A camera a tenth of a picometre from its target, with an up vector of that size, is a camera;
  // coincident points and a zero or parallel up are not, whatever the units.
  const Camera tiny = parse_camera("eye=0,0,1e-13 target=0,0,0 up=0,1e-13,0", Camera{});
  EXPECT_EQ(tiny.eye.z, 1e-13);
  const auto refused = [](const std::string& text) {
    try {
      parse_camera(text, Camera{});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(refused("eye=5e6,0,0 target=5e6,0,0").find("coincide"), std::string::npos);
  EXPECT_NE(refused("eye=1e-20,0,0 target=1e-20,0,0").find("coincide"), std::string::npos);
  EXPECT_NE(refused("up=0,0,0").find("no direction"), std::string::npos);
  EXPECT_NE(refused("eye=0,0,1e-12 target=0,0,0 up=0,0,1e-30").find("parallel"), std::string::npos);
}

TEST(Camera, UpAxesNameARightHandedBasisFacingTheDocumentedFront) {
  const std::map<std::string, std::pair<glm::dvec3, glm::dvec3>> documented = {  // name: up, front
      {"+y", {{0, 1, 0}, {0, 0, 1}}},  {"-y", {{0, -1, 0}, {0, 0, 1}}}, {"+z", {{0, 0, 1}, {0, -1, 0}}},
      {"-z", {{0, 0, -1}, {0, 1, 0}}}, {"+x", {{1, 0, 0}, {0, 0, 1}}},  {"-x", {{-1, 0, 0}, {0, 0, 1}}}};
  for (const auto& [name, axes] : documented) {
    const ViewBasis b = parse_up_axis(name);
    EXPECT_EQ(b.up, axes.first) << name;
    EXPECT_EQ(b.front, axes.second) << name;
    EXPECT_EQ(b.right, glm::cross(b.up, b.front)) << name;
    EXPECT_EQ(glm::dot(glm::cross(b.right, b.up), b.front), 1.0) << name << ": right, up, front are right-handed";
    EXPECT_EQ(up_axis_name(b), name);
  }
  EXPECT_EQ(parse_up_axis("z").up, glm::dvec3(0, 0, 1));
  EXPECT_EQ(parse_up_axis("Y").up, glm::dvec3(0, 1, 0));
  EXPECT_EQ(parse_up_axis("+z").right, glm::dvec3(1, 0, 0)) << "a Z-up front view keeps +X to the right";
  for (const char* bad : {"", "w", "yy", "+", "--y", "y+", "1"})
    EXPECT_THROW(parse_up_axis(bad), std::invalid_argument) << "'" << bad << "'";
}

TEST(Camera, TheDefaultViewIsTheFrontUnlessTheBoxIsFlatOrThinThatWay) {
  // Closed forms over a box of extents (ex, ey, ez), +Y up: seen from the front it shows ex ey; turned 45
  // degrees (ex ey + ey ez) / sqrt 2, raised 45 degrees (ex ey + ex ez) / sqrt 2, from the isometric view
  // (ex ey + ey ez + ex ez) / sqrt 3. The front is kept while it shows a third of the best of these.
  const auto seen_from = [](const glm::dvec3& size, const ViewBasis& b = {}) {
    const Camera c = default_camera(glm::dvec3(3, -2, 7) - 0.5 * size, glm::dvec3(3, -2, 7) + 0.5 * size, b);
    EXPECT_EQ(c.target, glm::dvec3(3, -2, 7));
    const double r = size == glm::dvec3(0.0) ? 1.0 : 0.5 * glm::length(size);  // box_radius: 1 for no size
    EXPECT_NEAR(glm::length(c.eye - c.target), r / std::sin(glm::radians(22.5)), 1e-12 * r);
    EXPECT_EQ(c.up, b.up);
    return glm::normalize(c.eye - c.target);
  };
  const double h = std::sqrt(0.5), t = 1.0 / std::sqrt(3.0);
  const auto near = [](const glm::dvec3& a, const glm::dvec3& b) { return glm::length(a - b) < 1e-12; };
  EXPECT_EQ(seen_from({0.84, 1.0, 0.76}), glm::dvec3(0, 0, 1)) << "armadillo's box: from +Z, exactly";
  EXPECT_EQ(seen_from({1.0, 1.0, 0.0}), glm::dvec3(0, 0, 1)) << "a sheet facing +Z";
  EXPECT_TRUE(near(seen_from({1.0, 0.0, 1.0}), {0, h, h})) << "a sheet lying flat: raised 45 degrees";
  EXPECT_TRUE(near(seen_from({0.0, 1.0, 1.0}), {h, 0, h})) << "a sheet edge-on to +Z: turned 45 degrees";
  EXPECT_TRUE(near(seen_from({0.11, 0.11, 1.0}), {t, t, t})) << "a rod pointing at the camera: isometric";
  // A 1 x 1 x L box shows 1 from the front and (1 + 2L) / sqrt 3 isometrically: a third of it up to
  // L = (3 sqrt 3 - 1) / 2 = 2.098.
  EXPECT_EQ(seen_from({1.0, 1.0, 2.05}), glm::dvec3(0, 0, 1));
  EXPECT_TRUE(near(seen_from({1.0, 1.0, 2.15}), {t, t, t}));
  // With +Z up the front is -Y: a box standing along Z is seen from the front, one lying flat from above.
  const ViewBasis z_up = parse_up_axis("z");
  EXPECT_EQ(seen_from({0.42, 0.3, 1.0}, z_up), glm::dvec3(0, -1, 0)) << "man.off, standing along +Z";
  EXPECT_TRUE(near(seen_from({1.0, 1.0, 0.0}, z_up), {0, -h, h}));
  EXPECT_EQ(seen_from({0.0, 0.0, 0.0}), glm::dvec3(0, 0, 1)) << "a box of no size";
}

TEST_F(EditorState, AnUpAxisOfZFramesItsDefaultViewAndOrbitsAboutZ) {
  // The bar (1 x 4 x 1 along Y) with +Z up is a rod pointing at the front (-Y): isometric, from (1, -1, 1).
  editor_->set_view_up(parse_up_axis("z"));
  const Eigen::Vector3d target = eigen(editor_->camera().target);
  const test::Pinhole framed = model();
  EXPECT_LT(((framed.eye - target).normalized() - Eigen::Vector3d(1, -1, 1).normalized()).norm(), 1e-12);
  EXPECT_EQ(eigen(editor_->camera().up), Eigen::Vector3d(0, 0, 1));
  EXPECT_GT(framed.up.z(), 0.8) << "+Z is up in the image";
  press({5, 5});
  drag_to({5, 5}, {105, 5});
  const test::Pinhole turned = model();
  EXPECT_NEAR(turned.eye.z(), framed.eye.z(), 1e-9) << "a horizontal drag turns about +Z";
  EXPECT_NEAR((turned.eye - target).norm(), (framed.eye - target).norm(), 1e-9);
  EXPECT_GT((turned.eye - framed.eye).norm(), 0.1);
  editor_->key(GLFW_KEY_F, {});
  EXPECT_LT((model().eye - framed.eye).norm(), 1e-9) << "F frames from the same default";
  editor_->set_view_up(parse_up_axis("y"));
  const test::Pinhole documented = test::Pinhole::default_for(mesh_.positions, width, height);
  EXPECT_LT((model().eye - documented.eye).norm(), 1e-9) << "+Y up again: the documented front view";
}

TEST_F(EditorState, ResetAndClearKeys) {
  drag_painted_bar({100, 0});
  ASSERT_TRUE(editor_->wait_solver(60));
  ASSERT_GT((editor_->last_pose()->exact - mesh_.positions).cwiseAbs().maxCoeff(), 0.1);
  editor_->key(GLFW_KEY_R, {});  // the handles return to rest, and so does the pose, exactly
  ASSERT_TRUE(editor_->wait_solver(60));
  for (const auto& [v, t] : handles()) EXPECT_EQ(t, mesh_.positions.row(v).transpose());
  EXPECT_TRUE((editor_->last_pose()->exact.array() == mesh_.positions.array()).all());
  editor_->key(GLFW_KEY_C, {});
  EXPECT_TRUE(fixed().empty());
  EXPECT_TRUE(handles().empty());
  editor_->key(GLFW_KEY_Z, Mods{false, true, false});  // ctrl+Z brings the constraints back
  EXPECT_FALSE(fixed().empty());
  EXPECT_FALSE(handles().empty());
}

TEST(DenseMeshHint, OffersSmoothRotationsFromTheDenseSizeOnUnlessTheyAreOn) {
  arap::SolverOptions o;
  for (arap::Energy e : {arap::Energy::spokes, arap::Energy::spokes_and_rims}) {
    o.energy = e;
    EXPECT_TRUE(suggests_smooth_rotations(dense_mesh_vertices, o)) << arap::to_string(e);
    EXPECT_TRUE(suggests_smooth_rotations(416'002, o)) << arap::to_string(e);
    EXPECT_FALSE(suggests_smooth_rotations(dense_mesh_vertices - 1, o)) << arap::to_string(e);
  }
  o.energy = arap::Energy::smooth_rotations;
  EXPECT_FALSE(suggests_smooth_rotations(416'002, o)) << "already on";
}

}  // namespace
}  // namespace engine

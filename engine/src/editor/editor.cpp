#include "engine/editor/editor.h"

#include <Eigen/Geometry>
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <thread>

#include "arap/diagnostics.h"
#include "arap/mesh_io.h"
#include "engine/render/heat_map.h"
#include "shared.h"

namespace engine {

namespace {

constexpr int role_free = 0, role_fixed = 1, role_handle = 2;
constexpr std::size_t undo_depth = 200;

// The point where a ray meets a plane, or nullopt when they are parallel.
std::optional<glm::dvec3> intersect(const Ray& ray, const glm::dvec3& point, const glm::dvec3& normal) {
  const double denom = glm::dot(ray.direction, normal);
  if (std::abs(denom) < 1e-12) return std::nullopt;
  return ray.origin + ray.direction * (glm::dot(point - ray.origin, normal) / denom);
}

// The point of the line through `point` along the unit `axis` nearest the ray, or nullopt when the two
// are (nearly) parallel: an axis seen end-on gives no way to read a move along it.
std::optional<glm::dvec3> nearest_on_line(const Ray& ray, const glm::dvec3& point, const glm::dvec3& axis) {
  const glm::dvec3 d = glm::normalize(ray.direction), w = point - ray.origin;
  const double b = glm::dot(axis, d), denom = 1.0 - b * b;
  if (denom < 1e-6) return std::nullopt;
  return point + axis * ((b * glm::dot(d, w) - glm::dot(axis, w)) / denom);
}

glm::dvec3 world_axis(int k) {
  glm::dvec3 a(0.0);
  a[k] = 1.0;
  return a;
}

}  // namespace

Editor::Editor(arap::Mesh mesh, PickFunction pick) : mesh_(std::move(mesh)), pick_(std::move(pick)), worker_(mesh_) {
  options_.max_iterations = interactive_safety_cap;
  const int n = mesh_.vertex_count();
  state_.role.assign(static_cast<std::size_t>(n), role_free);
  state_.target = mesh_.positions;
  exact_ = mesh_.positions;
  display_.resize(static_cast<std::size_t>(n) * 3);
  worker_.frame().write(mesh_.positions, display_.data());
  flags_.assign(static_cast<std::size_t>(n), 0);
  corner_of_.assign(static_cast<std::size_t>(n), -1);
  for (int f = mesh_.triangle_count() - 1; f >= 0; --f)
    for (int k = 0; k < 3; ++k) corner_of_[static_cast<std::size_t>(mesh_.triangles(f, k))] = f;
  diagonal_ = (mesh_.positions.colwise().maxCoeff() - mesh_.positions.colwise().minCoeff()).norm();
  frame_mesh();
}

void Editor::frame_mesh() {
  arap::Mesh posed = mesh_;
  posed.positions = exact_;
  const arap::MeshStats s = arap::compute_stats(posed);
  camera_.frame({s.bbox_min.x(), s.bbox_min.y(), s.bbox_min.z()}, {s.bbox_max.x(), s.bbox_max.y(), s.bbox_max.z()});
}

void Editor::set_view_up(const ViewBasis& basis) {
  camera_.set_basis(basis);
  if (mirror_) build_mirror_map();  // the plane is normal to the view's right axis
  frame_mesh();
}

void Editor::set_viewport(int width, int height) {
  width_ = std::max(width, 1);
  height_ = std::max(height, 1);
}

namespace {

glm::dvec2 to_pixels(const glm::dvec4& clip, int width, int height) {
  return {(clip.x / clip.w + 1.0) * 0.5 * width, (clip.y / clip.w + 1.0) * 0.5 * height};
}

}  // namespace

glm::dvec2 Editor::project(const glm::dvec3& p) const {
  return to_pixels(camera().view_projection(static_cast<double>(width_) / height_) * glm::dvec4(p, 1.0), width_, height_);
}

std::optional<std::pair<glm::dvec2, glm::dvec2>> Editor::axis_line() const {
  if (axis_lock_ < 0 || (gesture_ != Gesture::drag && gesture_ != Gesture::rotate)) return std::nullopt;
  const glm::dvec3 pivot = gesture_ == Gesture::drag ? grab_point_ : grab_centroid_;
  // Half the eye's distance either way: both ends stay in front of the eye, and the line spans the view.
  const glm::dvec3 reach = world_axis(axis_lock_) * (0.5 * glm::length(pivot - camera().eye));
  return std::make_pair(project(pivot - reach), project(pivot + reach));
}

std::optional<PickHit> Editor::pick_near(double x, double y, const std::function<bool(int)>& wanted) const {
  const std::optional<PickHit> hit = pick_(x, y);
  if (hit && wanted(hit->vertex)) return hit;
  if (!(pick_radius > 0)) return hit;
  // The wanted vertices within the radius on screen, in front of the camera, nearest first.
  const Camera cam = camera();
  const glm::dmat4 view_projection = cam.view_projection(static_cast<double>(width_) / height_);
  std::vector<std::pair<double, int>> near;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    // Unreferenced vertices, and the unwanted ones before any arithmetic (a press wants handles only).
    if (corner_of_[static_cast<std::size_t>(v)] < 0 || !wanted(v)) continue;
    const glm::dvec4 clip = view_projection * glm::dvec4(exact_(v, 0), exact_(v, 1), exact_(v, 2), 1.0);
    if (clip.w <= 0.0) continue;  // behind the eye
    const double d = glm::length(to_pixels(clip, width_, height_) - glm::dvec2(x, y));
    if (d <= pick_radius) near.emplace_back(d, v);
  }
  std::sort(near.begin(), near.end());
  // Visible: nothing at its own pixel (a silhouette tip) or nothing there nearer than it by more than a
  // fiftieth of the mesh; the hit under the cursor, if any, must not be nearer either. A few picks at most.
  const double slack = 0.02 * diagonal_;
  const double hit_depth = hit ? glm::length(hit->position - cam.eye) : 1e300;
  for (std::size_t k = 0; k < std::min<std::size_t>(near.size(), 4); ++k) {
    const int v = near[k].second;
    const glm::dvec3 p(exact_(v, 0), exact_(v, 1), exact_(v, 2));
    const double depth = glm::length(p - cam.eye);
    if (depth > hit_depth + slack) continue;
    const glm::dvec2 at = project(p);
    const std::optional<PickHit> there = pick_(at.x, at.y);
    if (there && glm::length(there->position - cam.eye) < depth - slack) continue;
    PickHit out;
    out.vertex = v;
    out.triangle = corner_of_[static_cast<std::size_t>(v)];
    out.position = p;
    return out;
  }
  return hit;
}

void Editor::push_undo() {
  finish_turn();
  undo_.push_back({state_, exact_});
  if (undo_.size() > undo_depth) undo_.pop_front();
  redo_.clear();
}

void Editor::restore(const Snapshot& s) {
  state_ = s.state;
  group_ = std::min(group_, state_.groups - 1);
  exact_ = s.pose;
  worker_.frame().write(exact_, display_.data());
  ++display_version_;
  refresh_flags();
  post(false, exact_, true);  // the exact pose, without iterating
}

// Moves the newest snapshot of `from` into effect, keeping the current state on `to`.
bool Editor::step(std::deque<Snapshot>& from, std::deque<Snapshot>& to) {
  if (from.empty()) return false;
  turn_steps_.reset();
  to.push_back({state_, exact_});
  const Snapshot s = std::move(from.back());
  from.pop_back();
  restore(s);
  return true;
}

bool Editor::undo() { return step(undo_, redo_); }
bool Editor::redo() { return step(redo_, undo_); }

void Editor::new_handle_group() { group_ = state_.groups++; }

std::optional<Eigen::Vector3d> Editor::group_offset(int group) const {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int count = 0;
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (state_.role[static_cast<std::size_t>(v)] == role_handle + group) {
      sum += (state_.target.row(v) - mesh_.positions.row(v)).transpose();
      ++count;
    }
  if (count == 0) return std::nullopt;
  return sum / count;
}

void Editor::set_group_offset(int group, const Eigen::Vector3d& offset) {
  const std::optional<Eigen::Vector3d> now = group_offset(group);
  if (!now || !offset.allFinite()) return;
  push_undo();
  // A translation of the whole group: a turn it was given stays.
  const Eigen::RowVector3d delta = (offset - *now).transpose();
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (state_.role[static_cast<std::size_t>(v)] == role_handle + group) state_.target.row(v) += delta;
  dirty_ = true;
}

void Editor::turn_group(int group, int axis, double degrees) {
  if (axis < 0 || axis > 2 || !(std::abs(degrees) <= max_turn_degrees)) return;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  int count = 0;
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (state_.role[static_cast<std::size_t>(v)] == role_handle + group) centroid += state_.target.row(v).transpose(), ++count;
  if (count == 0) return;
  push_undo();
  const int steps = std::max(1, static_cast<int>(std::ceil(std::abs(degrees) / max_turn_step_degrees - 1e-9)));
  turn_steps_ = TurnSteps{group, axis, steps, 0, degrees, centroid / count, state_.target};
  apply_turn_step(1);
  if (steps == 1) turn_steps_.reset();
}

void Editor::apply_turn_step(int k) {
  const TurnSteps& t = *turn_steps_;
  const double radians = t.degrees * k / t.steps * (EIGEN_PI / 180.0);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(radians, Eigen::Vector3d::Unit(t.axis)).toRotationMatrix();
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (state_.role[static_cast<std::size_t>(v)] == role_handle + t.group)
      state_.target.row(v) = (t.centroid + turn * (t.from.row(v).transpose() - t.centroid)).transpose();
  dirty_ = true;
}

void Editor::finish_turn() {
  if (!turn_steps_) return;
  apply_turn_step(turn_steps_->steps);
  turn_steps_.reset();
}

std::optional<std::pair<int, int>> Editor::turn_progress() const {
  if (!turn_steps_) return std::nullopt;
  return std::pair{turn_steps_->done + 1, turn_steps_->steps};
}

bool Editor::grow_region(int rings) {
  if (tool_ != Tool::paint_fixed && tool_ != Tool::paint_handle) return false;
  const int region = paint_role(), n = mesh_.vertex_count();
  const bool grow = rings > 0;
  const long long limit = std::abs(static_cast<long long>(rings));
  // The edges as neighbour lists (an interior edge listed twice, which the search does not mind).
  std::vector<int> start(static_cast<std::size_t>(n) + 1, 0), next(6 * static_cast<std::size_t>(mesh_.triangle_count()));
  for (int f = 0; f < mesh_.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) start[static_cast<std::size_t>(mesh_.triangles(f, k)) + 1] += 2;
  for (int v = 0; v < n; ++v) start[static_cast<std::size_t>(v) + 1] += start[static_cast<std::size_t>(v)];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int f = 0; f < mesh_.triangle_count(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh_.triangles(f, k), b = mesh_.triangles(f, (k + 1) % 3);
      next[static_cast<std::size_t>(fill[static_cast<std::size_t>(a)]++)] = b;
      next[static_cast<std::size_t>(fill[static_cast<std::size_t>(b)]++)] = a;
    }
  // Breadth first, a ring at a time: grown, from the region into free vertices; shrunk, from outside the
  // region into it. Linear in the mesh whatever the rings (the panel's "fill" asks for all of them).
  const std::vector<int>& was = state_.role;
  std::vector<int> role = was, front;
  std::vector<char> reached(static_cast<std::size_t>(n), 0);
  for (int v = 0; v < n; ++v)
    if ((was[static_cast<std::size_t>(v)] == region) == grow) reached[static_cast<std::size_t>(v)] = 1, front.push_back(v);
  for (long long ring = 1; ring <= limit && !front.empty(); ++ring) {
    std::vector<int> ahead;
    for (const int v : front)
      for (int e = start[static_cast<std::size_t>(v)]; e < start[static_cast<std::size_t>(v) + 1]; ++e) {
        const auto w = static_cast<std::size_t>(next[static_cast<std::size_t>(e)]);
        if (reached[w] || was[w] != (grow ? role_free : region)) continue;
        reached[w] = 1;
        role[w] = grow ? region : role_free;
        ahead.push_back(static_cast<int>(w));
      }
    front = std::move(ahead);
  }
  if (role == was) return false;
  push_undo();
  for (int v = 0; v < n; ++v) assign_role(v, role[static_cast<std::size_t>(v)]);
  refresh_flags();
  dirty_ = true;
  return true;
}

void Editor::clear_constraints() {
  push_undo();
  std::fill(state_.role.begin(), state_.role.end(), role_free);
  group_ = 0;
  state_.groups = 1;
  refresh_flags();
  dirty_ = true;
}

void Editor::reset_pose() {
  push_undo();
  state_.target = mesh_.positions;
  // With every target at rest the rest pose is the solution (zero energy): publish it exactly rather than
  // iterate to it through rounding.
  post(true, mesh_.positions, true);
}

void Editor::set_constraints(const arap::Constraints& c) {
  const int n = mesh_.vertex_count();
  for (int v : c.fixed)
    if (v < 0 || v >= n) throw arap::Error(fmt::format("fixed vertex {} is out of range (the mesh has {} vertices)", v, n));
  for (const auto& h : c.handles)
    if (h.vertex < 0 || h.vertex >= n)
      throw arap::Error(fmt::format("handle vertex {} is out of range (the mesh has {} vertices)", h.vertex, n));
  // The file's groups, numbered 0, 1, ... in their order (a file may skip numbers; the editor's groups do not).
  std::vector<int> groups;
  for (const auto& h : c.handles) groups.push_back(h.group);
  std::sort(groups.begin(), groups.end());
  groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
  push_undo();
  std::fill(state_.role.begin(), state_.role.end(), role_free);
  for (int v : c.fixed) state_.role[static_cast<std::size_t>(v)] = role_fixed;
  for (const auto& h : c.handles) {
    const auto group = std::lower_bound(groups.begin(), groups.end(), h.group) - groups.begin();
    state_.role[static_cast<std::size_t>(h.vertex)] = role_handle + static_cast<int>(group);
    state_.target.row(h.vertex) = h.position.transpose();
  }
  group_ = 0;
  state_.groups = std::max(1, static_cast<int>(groups.size()));
  refresh_flags();
  dirty_ = true;
}

EditSession Editor::session() const { return {state_.role, state_.target, state_.groups, exact_, options_}; }

void Editor::restore_session(const EditSession& s) {
  const Eigen::Index n = mesh_.vertex_count();
  if (static_cast<Eigen::Index>(s.role.size()) != n || s.target.rows() != n || s.pose.rows() != n)
    throw arap::Error(fmt::format("the session has {} vertices, the mesh {}", s.pose.rows(), n));
  if (s.groups < 1) throw arap::Error(fmt::format("the session has {} handle groups (at least 1)", s.groups));
  for (int r : s.role)
    if (r < role_free || r >= role_handle + s.groups)
      throw arap::Error(fmt::format("the session has a vertex role {} outside 0..{}", r, role_handle + s.groups - 1));
  if (!s.pose.allFinite() || !s.target.allFinite()) throw arap::Error("the session has non-finite positions");
  push_undo();
  options_ = s.options;
  restore({{s.role, s.target, s.groups}, s.pose});
}

arap::Constraints Editor::constraints() const {
  arap::Constraints c;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const int r = state_.role[static_cast<std::size_t>(v)];
    if (r == role_fixed) c.fixed.push_back(v);
    else if (r >= role_handle) c.handles.push_back({v, state_.target.row(v).transpose(), r - role_handle});
  }
  return c;
}

std::string Editor::export_pose(const std::string& path) const {
  return fmt::format("wrote {}{}", path, arap::pose_written_note(arap::save_pose(path, mesh_, exact_, source_.get()), source_.get(), path));
}

void Editor::set_solver_options(const arap::SolverOptions& o) {
  options_ = o;
  dirty_ = true;
}

void Editor::refresh_flags() {
  fixed_count_ = 0;
  group_sizes_.assign(static_cast<std::size_t>(state_.groups), 0);
  for (std::size_t v = 0; v < flags_.size(); ++v) {
    const int r = state_.role[v];
    if (r == role_fixed) ++fixed_count_;
    if (r >= role_handle && r - role_handle < state_.groups) ++group_sizes_[static_cast<std::size_t>(r - role_handle)];
    uint32_t f = r == role_fixed ? VERTEX_FIXED : r >= role_handle ? VERTEX_HANDLE : 0u;
    if (static_cast<int>(v) == hovered_) f |= VERTEX_HOVERED;
    if (r >= role_handle && r - role_handle == drag_group_ && gesture_ != Gesture::none) f |= VERTEX_SELECTED;
    flags_[v] = f;
  }
  if (rigidity_map_) {
    if (rigidity_.size() == flags_.size()) colour_vertices(rigidity_, rigidity_scale(), flags_);
  } else if (file_colours_ && has_vertex_colours()) {
    colour_vertices(source_->colours, flags_);
  }
}

void Editor::set_source(std::shared_ptr<const arap::SourceFile> source) {
  source_ = std::move(source);
  file_colours_ = has_file_colours();
  refresh_flags();
}

void Editor::set_file_colours(bool on) {
  file_colours_ = on && has_file_colours();
  refresh_flags();
}

void Editor::set_rigidity_scale(double top) {
  rigidity_fixed_ = top > 0 && std::isfinite(top) ? top : 0.0;
  refresh_flags();
}

void Editor::set_rigidity_map(bool on) {
  if (on == rigidity_map_) return;
  rigidity_map_ = on;
  worker_.set_rigidity(on);
  if (on) dirty_ = true;  // a pose that carries the map
  else rigidity_.clear();
  refresh_flags();
}

int Editor::paint_role() const {
  return tool_ == Tool::paint_fixed ? role_fixed : tool_ == Tool::paint_handle ? role_handle + group_ : role_free;
}

bool Editor::assign_role(int v, int role) {
  int& r = state_.role[static_cast<std::size_t>(v)];
  if (r == role) return false;
  r = role;
  if (role >= role_handle) state_.target.row(v) = exact_.row(v);  // a new handle stays where it is
  return true;
}

bool Editor::paint_vertex(int v, int role) {
  bool changed = assign_role(v, role);
  if (mirror_) mirror_map_.for_each_image(v, [&](int w) { changed |= assign_role(w, role); });
  return changed;
}

void Editor::build_mirror_map() {
  // The plane through the box's centre, normal to the world axis across which the most vertices pair: the
  // view's right axis first (a figure facing the camera), then the others (a cow seen from its side).
  const Eigen::Vector3d right(camera_.basis().right.x, camera_.basis().right.y, camera_.basis().right.z);
  if (!mirror_map_.empty() && mirror_basis_ == right) return;
  mirror_basis_ = right;
  const Eigen::RowVector3d centre = 0.5 * (mesh_.positions.colwise().maxCoeff() + mesh_.positions.colwise().minCoeff());
  // A reach of 3% of the diagonal: a scan's sides differ by a few edges (armadillo: 89% of its vertices pair,
  // 64% within two edges); an exactly symmetric mesh pairs every vertex with its image at any reach.
  std::vector<MirrorMap::Plane> planes = {{right, right.dot(centre.transpose())}};
  for (int k = 0; k < 3; ++k)
    if (std::abs(Eigen::Vector3d::Unit(k).dot(right)) < 0.5) planes.push_back({Eigen::Vector3d::Unit(k), centre(k)});
  mirror_map_ = MirrorMap::across_best(mesh_.positions, planes, 0.03 * diagonal_);
}

void Editor::set_mirror(bool on) {
  mirror_ = on;
  if (on) build_mirror_map();
}

void Editor::paint_at(double x, double y) {
  const std::optional<PickHit> hit = pick_near(x, y, [](int) { return true; });
  if (!hit) return;
  // Screen-space brush over the vertices in front: within the radius on screen, and not farther from the
  // eye than the surface under the cursor by more than a tenth of the scene.
  const Camera cam = camera();
  const double hit_depth = glm::length(hit->position - cam.eye);
  const double diagonal = diagonal_, slack = 0.1 * diagonal;
  const int role = paint_role();
  bool changed = false;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const glm::dvec3 p(exact_(v, 0), exact_(v, 1), exact_(v, 2));
    const bool inside = surface_brush ? glm::length(p - hit->position) <= brush_radius * 1e-3 * diagonal
                                      : glm::length(project(p) - glm::dvec2(x, y)) <= brush_radius &&
                                            glm::length(p - cam.eye) <= hit_depth + slack;
    if (!inside && v != hit->vertex) continue;  // the vertex under the cursor is painted whatever the radius
    changed |= paint_vertex(v, role);
  }
  if (changed) {
    refresh_flags();
    dirty_ = true;
  }
}

std::optional<std::pair<glm::dvec2, glm::dvec2>> Editor::selection_box() const {
  if (gesture_ != Gesture::box || !lasso_.empty()) return std::nullopt;
  return std::pair(box_from_, glm::dvec2(mouse_x_, mouse_y_));
}

std::vector<glm::dvec2> Editor::selection_lasso() const {
  if (gesture_ != Gesture::box || lasso_.empty()) return {};
  std::vector<glm::dvec2> out = lasso_;
  out.emplace_back(mouse_x_, mouse_y_);
  return out;
}

namespace {

// The nearest surface's depth (clip w) at each pixel centre of a box of the screen, rasterised on the CPU
// from the triangles that reach it: what a box in view compares its vertices with.
class BoxDepth {
 public:
  BoxDepth(const glm::ivec2& lo, const glm::ivec2& hi) : lo_(lo), size_(glm::max(hi - lo + 1, glm::ivec2(0))) {
    depth_.assign(static_cast<std::size_t>(size_.x) * static_cast<std::size_t>(size_.y), std::numeric_limits<double>::infinity());
  }
  // A triangle of pixel positions with their depths (all in front of the eye).
  void add(const glm::dvec2 (&p)[3], const glm::dvec3& w) {
    const auto edge = [](glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); };
    const double area = edge(p[0], p[1], p[2]);
    if (!(std::abs(area) > 0)) return;
    const glm::dvec2 bmin = glm::min(glm::min(p[0], p[1]), p[2]), bmax = glm::max(glm::max(p[0], p[1]), p[2]);
    const int x0 = std::max(lo_.x, static_cast<int>(std::floor(bmin.x))), x1 = std::min(lo_.x + size_.x - 1, static_cast<int>(std::ceil(bmax.x)));
    const int y0 = std::max(lo_.y, static_cast<int>(std::floor(bmin.y))), y1 = std::min(lo_.y + size_.y - 1, static_cast<int>(std::ceil(bmax.y)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const glm::dvec2 c(x + 0.5, y + 0.5);
        const double l0 = edge(p[1], p[2], c) / area, l1 = edge(p[2], p[0], c) / area, l2 = 1.0 - l0 - l1;
        if (l0 < 0 || l1 < 0 || l2 < 0) continue;
        // 1 / w is affine on the screen.
        double& d = depth_[index(x, y)];
        d = std::min(d, 1.0 / (l0 / w.x + l1 / w.y + l2 / w.z));
      }
  }
  // The farthest of the nearest surfaces at the pixels round `at` (a vertex on a silhouette has the
  // background beside it, and a vertex on an edge the triangles either side).
  double around(const glm::dvec2& at) const {
    double out = 0;
    const int cx = static_cast<int>(std::floor(at.x)), cy = static_cast<int>(std::floor(at.y));
    for (int y = cy - 1; y <= cy + 1; ++y)
      for (int x = cx - 1; x <= cx + 1; ++x)
        out = std::max(out, x < lo_.x || y < lo_.y || x >= lo_.x + size_.x || y >= lo_.y + size_.y
                                ? std::numeric_limits<double>::infinity()
                                : depth_[index(x, y)]);
    return out;
  }

 private:
  std::size_t index(int x, int y) const { return static_cast<std::size_t>(y - lo_.y) * static_cast<std::size_t>(size_.x) + static_cast<std::size_t>(x - lo_.x); }
  glm::ivec2 lo_, size_;
  std::vector<double> depth_;
};

// Whether a point is inside a closed outline of pixels, even-odd (a lasso that crosses itself leaves the
// doubly enclosed part out, as drawing programs do). The edges are listed by the rows of pixels they span,
// so a point tests only the few that cross its row.
class LassoTest {
 public:
  LassoTest(const std::vector<glm::dvec2>& outline, double lo_y, double hi_y) : points_(outline) {
    row0_ = std::floor(lo_y);
    const double span = std::floor(hi_y) - row0_ + 1;
    if (!(span <= 1 << 16)) {  // a drag far past the window (or a script's): every edge for every point
      all_.resize(points_.size());
      for (std::size_t e = 0; e < points_.size(); ++e) all_[e] = static_cast<int>(e);
      return;
    }
    rows_.resize(static_cast<std::size_t>(span));
    for (std::size_t e = 0; e < points_.size(); ++e) {
      const glm::dvec2 a = points_[e], b = points_[(e + 1) % points_.size()];
      const auto first = static_cast<std::size_t>(std::floor(std::min(a.y, b.y)) - row0_);
      const auto last = static_cast<std::size_t>(std::floor(std::max(a.y, b.y)) - row0_);
      for (std::size_t r = first; r <= last; ++r) rows_[r].push_back(static_cast<int>(e));
    }
  }
  bool contains(const glm::dvec2& p) const {
    const double r = std::floor(p.y) - row0_;
    const std::vector<int>* edges = &all_;
    if (!rows_.empty()) {
      if (!(r >= 0 && r < static_cast<double>(rows_.size()))) return false;
      edges = &rows_[static_cast<std::size_t>(r)];
    }
    bool in = false;
    for (const int e : *edges) {
      const glm::dvec2 a = points_[static_cast<std::size_t>(e)], b = points_[(static_cast<std::size_t>(e) + 1) % points_.size()];
      if ((a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y)) in = !in;
    }
    return in;
  }

 private:
  std::vector<glm::dvec2> points_;
  double row0_ = 0;
  std::vector<std::vector<int>> rows_;
  std::vector<int> all_;
};

}  // namespace

void Editor::box_select(const glm::dvec2& a, const glm::dvec2& b) {
  const glm::dvec2 lo = glm::min(a, b), hi = glm::max(a, b);
  select_inside(lo, hi, [&](const glm::dvec2& p) { return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y; });
}

void Editor::lasso_select(const std::vector<glm::dvec2>& outline) {
  if (outline.size() < 3) return;
  glm::dvec2 lo = outline[0], hi = outline[0];
  for (const glm::dvec2& p : outline) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const LassoTest test(outline, lo.y, hi.y);
  select_inside(lo, hi, [&](const glm::dvec2& p) { return test.contains(p); });
}

template <class Inside>
void Editor::select_inside(const glm::dvec2& lo, const glm::dvec2& hi, const Inside& inside) {
  const glm::dmat4 view_projection = camera().view_projection(static_cast<double>(width_) / height_);
  const int n = mesh_.vertex_count();
  std::vector<glm::dvec2> at(static_cast<std::size_t>(n));
  std::vector<double> w(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v) {
    const glm::dvec4 clip = view_projection * glm::dvec4(exact_(v, 0), exact_(v, 1), exact_(v, 2), 1.0);
    w[static_cast<std::size_t>(v)] = clip.w;
    if (clip.w > 0.0) at[static_cast<std::size_t>(v)] = to_pixels(clip, width_, height_);
  }
  // In view: not behind the nearest surface round its pixel by more than a two-hundredth of the mesh. The
  // box can reach through (box_through): round the feet from the front it fixes their backs too.
  // The depth is needed only where the box meets the window (a drag may run far past its edges, and a script
  // anywhere): off the window nothing is in view.
  const glm::dvec2 window(width_, height_);
  std::optional<BoxDepth> depth;
  if (!box_through) {
    const glm::dvec2 from = glm::clamp(lo, glm::dvec2(0.0), window) - 1.0, to = glm::clamp(hi, glm::dvec2(0.0), window) + 1.0;
    depth.emplace(glm::ivec2(glm::floor(from)), glm::ivec2(glm::floor(to)));
    for (int f = 0; f < mesh_.triangle_count(); ++f) {
      const int i = mesh_.triangles(f, 0), j = mesh_.triangles(f, 1), k = mesh_.triangles(f, 2);
      const glm::dvec3 ws(w[static_cast<std::size_t>(i)], w[static_cast<std::size_t>(j)], w[static_cast<std::size_t>(k)]);
      if (!(ws.x > 0 && ws.y > 0 && ws.z > 0)) continue;  // (a triangle across the eye's plane is left out)
      const glm::dvec2 p[3] = {at[static_cast<std::size_t>(i)], at[static_cast<std::size_t>(j)], at[static_cast<std::size_t>(k)]};
      depth->add(p, ws);
    }
  }
  const double slack = 0.005 * diagonal_;
  const int role = paint_role();
  bool changed = false;
  for (int v = 0; v < n; ++v) {
    if (corner_of_[static_cast<std::size_t>(v)] < 0) continue;  // unreferenced: not drawn
    const glm::dvec2 p = at[static_cast<std::size_t>(v)];
    if (!(w[static_cast<std::size_t>(v)] > 0.0)) continue;  // behind the eye
    if (!inside(p)) continue;
    if (depth && (!(p.x >= 0 && p.y >= 0 && p.x <= window.x && p.y <= window.y) ||
                  w[static_cast<std::size_t>(v)] > depth->around(p) + slack))
      continue;
    changed |= paint_vertex(v, role);
  }
  if (changed) {
    refresh_flags();
    dirty_ = true;
  }
}

void Editor::mouse_move(double x, double y) {
  const double dx = x - mouse_x_, dy = y - mouse_y_;
  mouse_x_ = x;
  mouse_y_ = y;
  switch (gesture_) {
    case Gesture::orbit: camera_.orbit(dx, dy); break;
    case Gesture::pan: camera_.pan(dx, dy, height_); break;
    case Gesture::paint: paint_at(x, y); break;
    case Gesture::box:  // the box is selected on release; a lasso's outline grows by steps of 2 pixels
      if (!lasso_.empty() && glm::length(glm::dvec2(x, y) - lasso_.back()) >= 2.0) lasso_.emplace_back(x, y);
      break;
    case Gesture::drag:
    case Gesture::rotate: move_group(x, y); break;
    case Gesture::none:
      hover_pending_ = !ui_wants_mouse;  // one pick per frame, in update(), however many events arrive
      break;
  }
}

void Editor::move_group(double x, double y) {
  const auto each_dragged = [&](const auto& f) {
    for (int v = 0; v < mesh_.vertex_count(); ++v)
      if (state_.role[static_cast<std::size_t>(v)] == role_handle + drag_group_) f(v);
  };
  // Vertex v's target under the motion `move` of the grabbed side: beyond the plane, the mirror image of the
  // motion of its own image (M move(M q)); on the plane the mean of both, which keeps it there.
  const double grab_side = mirror_ ? mirror_map_.side({grab_point_.x, grab_point_.y, grab_point_.z}) : 0.0;
  const double on_plane = 1e-9 * diagonal_;
  const auto mirrored = [&](int v, const auto& move) -> Eigen::RowVector3d {
    const Eigen::Vector3d q = grab_targets_.row(v).transpose();
    const double side = mirror_map_.side(q);
    if (std::abs(grab_side) <= on_plane || (side * grab_side > 0 && std::abs(side) > on_plane)) return move(q).transpose();
    const Eigen::Vector3d image = mirror_map_.reflect(move(mirror_map_.reflect(q)));
    return (std::abs(side) > on_plane ? image : Eigen::Vector3d(0.5 * (image + move(q)))).transpose();
  };
  if (gesture_ == Gesture::drag) {
    // In the plane facing the camera, or along the locked world axis.
    const Ray ray = camera().ray(x, y, width_, height_);
    const auto p =
        axis_lock_ < 0 ? intersect(ray, grab_point_, grab_normal_) : nearest_on_line(ray, grab_point_, world_axis(axis_lock_));
    if (!p) return;
    const glm::dvec3 delta = *p - grab_point_;
    const Eigen::Vector3d d(delta.x, delta.y, delta.z);
    each_dragged([&](int v) { state_.target.row(v) = mirrored(v, [&](const Eigen::Vector3d& q) { return Eigen::Vector3d(q + d); }); });
    dirty_ = true;
    return;
  }
  const glm::dvec2 c = project(grab_centroid_);
  const double angle = std::atan2(y - c.y, x - c.x) - grab_angle_;
  // Screen y points down: a clockwise drag on screen turns the group clockwise as seen, about the view
  // axis or about the locked world axis (taken pointing away from the eye, as the view axis does).
  glm::dvec3 about = grab_normal_;
  if (axis_lock_ >= 0) about = world_axis(axis_lock_) * (glm::dot(world_axis(axis_lock_), grab_normal_) < 0 ? -1.0 : 1.0);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(angle, Eigen::Vector3d(about.x, about.y, about.z)).toRotationMatrix();
  const Eigen::RowVector3d centre(grab_centroid_.x, grab_centroid_.y, grab_centroid_.z);
  each_dragged([&](int v) {
    state_.target.row(v) = mirrored(v, [&](const Eigen::Vector3d& q) { return Eigen::Vector3d(rot * (q - centre.transpose()) + centre.transpose()); });
  });
  dirty_ = true;
}

void Editor::mouse_button(MouseButton button, bool pressed, Mods mods) {
  if (!pressed) {
    if (gesture_ == Gesture::drag || gesture_ == Gesture::rotate) drag_group_ = -1;
    if (gesture_ == Gesture::box && lasso_.empty()) box_select(box_from_, {mouse_x_, mouse_y_});
    if (gesture_ == Gesture::box && !lasso_.empty()) {
      lasso_.emplace_back(mouse_x_, mouse_y_);
      lasso_select(lasso_);
      lasso_.clear();
    }
    gesture_ = Gesture::none;
    axis_lock_ = -1;
    refresh_flags();
    return;
  }
  if (ui_wants_mouse || gesture_ != Gesture::none) return;
  if (button == MouseButton::right || button == MouseButton::middle || (button == MouseButton::left && mods.shift)) {
    gesture_ = Gesture::pan;
    return;
  }
  if (tool_ != Tool::drag && button == MouseButton::left && mods.ctrl) {
    push_undo();
    gesture_ = Gesture::box;
    box_from_ = {mouse_x_, mouse_y_};
    if (lasso) lasso_ = {box_from_};
    return;
  }
  if (tool_ != Tool::drag) {
    push_undo();
    gesture_ = Gesture::paint;
    paint_at(mouse_x_, mouse_y_);
    return;
  }
  // Drag mode: a press on a handle grabs its group (alt rotates it); anywhere else orbits.
  const std::optional<PickHit> hit =
      pick_near(mouse_x_, mouse_y_, [&](int v) { return state_.role[static_cast<std::size_t>(v)] >= role_handle; });
  int group = -1;
  if (hit) {
    const int r = state_.role[static_cast<std::size_t>(hit->vertex)];
    if (r >= role_handle) group = r - role_handle;
    for (int k = 0; k < 3 && group < 0; ++k) {
      const int rk = state_.role[static_cast<std::size_t>(mesh_.triangles(hit->triangle, k))];
      if (rk >= role_handle) group = rk - role_handle;
    }
  }
  if (group < 0) {
    gesture_ = Gesture::orbit;
    return;
  }
  push_undo();
  drag_group_ = group;
  const Camera cam = camera();
  grab_point_ = hit->position;
  grab_normal_ = glm::normalize(cam.target - cam.eye);
  grab_targets_ = state_.target;
  glm::dvec3 centroid(0.0);
  int count = 0;
  for (int v = 0; v < mesh_.vertex_count(); ++v)
    if (state_.role[static_cast<std::size_t>(v)] == role_handle + group) {
      centroid += glm::dvec3(state_.target(v, 0), state_.target(v, 1), state_.target(v, 2));
      ++count;
    }
  grab_centroid_ = centroid / static_cast<double>(std::max(count, 1));
  const glm::dvec2 c = project(grab_centroid_);
  grab_angle_ = std::atan2(mouse_y_ - c.y, mouse_x_ - c.x);
  gesture_ = mods.alt ? Gesture::rotate : Gesture::drag;
  refresh_flags();
}

void Editor::scroll(double dy) {
  if (!ui_wants_mouse) camera_.zoom(dy);
}

void Editor::key(int k, Mods mods) {
  if (ui_wants_keyboard) return;
  if (mods.ctrl && k == GLFW_KEY_Z) {
    if (mods.shift) redo();
    else undo();
    return;
  }
  if (mods.ctrl && k == GLFW_KEY_Y) {
    redo();
    return;
  }
  if ((gesture_ == Gesture::drag || gesture_ == Gesture::rotate) && (k == GLFW_KEY_X || k == GLFW_KEY_Y || k == GLFW_KEY_Z)) {
    // Mid-drag: lock the move to a world axis (the turn about it); the same key again frees it.
    const int axis = k - GLFW_KEY_X;
    axis_lock_ = axis_lock_ == axis ? -1 : axis;
    move_group(mouse_x_, mouse_y_);
    return;
  }
  switch (k) {
    case GLFW_KEY_1: tool_ = Tool::paint_fixed; break;
    case GLFW_KEY_2: tool_ = Tool::paint_handle; break;
    case GLFW_KEY_3: tool_ = Tool::erase; break;
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_0: tool_ = Tool::drag; break;
    case GLFW_KEY_N: new_handle_group(); break;
    case GLFW_KEY_F: frame_mesh(); break;
    case GLFW_KEY_W: wireframe = !wireframe; break;
    case GLFW_KEY_H: set_rigidity_map(!rigidity_map_); break;
    case GLFW_KEY_V: set_file_colours(!file_colours_); break;
    case GLFW_KEY_M: set_mirror(!mirror_); break;
    case GLFW_KEY_L: lasso = !lasso; break;
    case GLFW_KEY_R: reset_pose(); break;
    case GLFW_KEY_C: clear_constraints(); break;
    default: break;
  }
}

void Editor::character(unsigned int codepoint) {
  if (ui_wants_keyboard) return;  // a '-' typed into a number field
  if (codepoint == '+' || codepoint == '=') grow_region(1);
  else if (codepoint == '-') grow_region(-1);
}

void Editor::post(bool reset, const std::optional<arap::Positions>& start, bool hold) {
  SolveRequest r;
  for (int v = 0; v < mesh_.vertex_count(); ++v) {
    const int role = state_.role[static_cast<std::size_t>(v)];
    if (role == role_fixed) r.fixed.push_back(v);
    else if (role >= role_handle) r.handles.push_back(v);
  }
  r.targets.resize(static_cast<Eigen::Index>(r.handles.size()), 3);
  for (std::size_t h = 0; h < r.handles.size(); ++h)
    r.targets.row(static_cast<Eigen::Index>(h)) = state_.target.row(r.handles[h]);
  r.options = options_;
  r.reset = reset;
  r.start_pose = start;
  r.hold = hold;
  r.id = ++request_id_;
  input_time_ = std::chrono::steady_clock::now();
  settle_seconds_ = -1;
  worker_.post(std::move(r));
  dirty_ = false;
}

void Editor::update() {
  if (hover_pending_) {
    hover_pending_ = false;
    const std::optional<PickHit> hit = pick_near(mouse_x_, mouse_y_, [](int) { return true; });
    const int hovered = hit ? hit->vertex : -1;
    if (hovered != hovered_) {
      hovered_ = hovered;
      refresh_flags();
    }
  }
  if (dirty_) post(false, std::nullopt, false);
  while (worker_.acquire()) {
    const PublishedPose& p = worker_.pose();
    if (!p.error.empty()) {
      error_ = p.error;
      finish_turn();
      continue;
    }
    if (p.request_id == request_id_) error_.clear();
    display_ = p.positions;
    ++display_version_;
    exact_ = p.exact;
    pose_ = p;
    have_pose_ = true;
    if (turn_steps_ && p.request_id == request_id_ && p.final) {  // a step solved: the next
      if (++turn_steps_->done < turn_steps_->steps) apply_turn_step(turn_steps_->done + 1);
      else turn_steps_.reset();
    }
    if (p.request_id == request_id_ && p.stop == SolveStop::converged && settle_seconds_ < 0 && !turn_steps_) {
      settle_seconds_ = seconds_since_input();
      if (settle_history_.size() < 100000) settle_history_.push_back(settle_seconds_);
    }
    if (p.last_iteration_ms > 0) iterations_per_second_ = 1000.0 / p.last_iteration_ms;
    if (rigidity_map_ && !p.rigidity.empty()) {
      rigidity_ = p.rigidity;
      rigidity_auto_ = auto_scale(rigidity_);
      refresh_flags();
    }
  }
}

double Editor::seconds_since_input() const {
  if (request_id_ == 0) return 0;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - input_time_).count();
}

bool Editor::poll_settled() {
  update();
  if (dirty_ || worker_.busy()) return false;
  update();  // the pose published as the worker went idle, which may post a stepped turn's next step
  return !dirty_ && !turn_steps_;
}

bool Editor::wait_solver(double timeout_seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_seconds);
  while (std::chrono::steady_clock::now() < until) {
    if (poll_settled()) return true;
    worker_.wait_idle(0.05);
  }
  return false;
}

}  // namespace engine

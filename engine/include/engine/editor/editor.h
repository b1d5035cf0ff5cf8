#pragma once
// The editor's state and input handling, apart from any window or GPU: constraint painting, handle
// groups, dragging, the camera, undo and redo, and the requests to the solver worker. GLFW callbacks and
// the script player call the same input methods, so scripted sessions go through the real path.
#include <Eigen/Core>
#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arap/constraints.h"
#include "arap/mesh.h"
#include "arap/mesh_io.h"
#include "engine/editor/orbit_camera.h"
#include "engine/editor/mirror.h"
#include "engine/editor/solver_worker.h"

namespace engine {

enum class Tool { drag, paint_fixed, paint_handle, erase };
enum class MouseButton { left, right, middle };
struct Mods {
  bool shift = false, ctrl = false, alt = false;
};

// What the GPU pick found under a pixel.
struct PickHit {
  int triangle = -1;
  int vertex = -1;
  glm::dvec3 position{0.0};
};
using PickFunction = std::function<std::optional<PickHit>(double x, double y)>;

// Everything the recovery file keeps of an edit: each vertex's role with its handle group, the targets,
// the pose and the solver settings.
struct EditSession {
  std::vector<int> role;   // per vertex: 0 free, 1 fixed, 2 + g a handle of group g
  arap::Positions target;  // #V by 3; meaningful for handles
  int groups = 1;
  arap::Positions pose;    // #V by 3
  arap::SolverOptions options;
};

// Plain ARAP's minimum on a dense mesh folds at the triangles' scale, and reaching it takes hundreds of
// iterations (a drag on the 416k armadillo settles in 20 s); smooth rotations do not fold and settle in a
// few (2.7 s there; docs/PERFORMANCE.md, sessions 21 and 23). The panel offers them from this size on.
inline constexpr int dense_mesh_vertices = 100'000;
inline bool suggests_smooth_rotations(int vertex_count, const arap::SolverOptions& o) {
  return vertex_count >= dense_mesh_vertices && o.energy != arap::Energy::smooth_rotations;
}

class Editor {
 public:
  Editor(arap::Mesh mesh, PickFunction pick);

  // Input, in window pixels (origin top-left).
  void mouse_move(double x, double y);
  void mouse_button(MouseButton button, bool pressed, Mods mods);
  void scroll(double dy);
  void key(int glfw_key, Mods mods);
  // A character typed (GLFW's char callback: the user's keyboard layout, the keypad's too): "+" (or "=",
  // unshifted on a US layout) grows the painted region, "-" shrinks it.
  void character(unsigned int codepoint);
  void set_viewport(int width, int height);

  // Once per frame: takes the worker's newest pose and posts changed constraints.
  void update();

  // Commands (keys and the panel).
  void set_tool(Tool t) { tool_ = t; }
  Tool tool() const { return tool_; }
  void new_handle_group();
  // A handle group's mean displacement from rest (its targets' centroid less its rest centroid); nullopt
  // for a group without vertices.
  std::optional<Eigen::Vector3d> group_offset(int group) const;
  double diagonal() const { return diagonal_; }  // the rest mesh's bounding box
  // Translates the group so that its offset is `offset` (the panel's typed values), as one undoable step;
  // a group without vertices, or a value that is not finite, changes nothing.
  void set_group_offset(int group, const Eigen::Vector3d& offset);
  // Turns the group's targets by `degrees` (right-handed) about the world axis `axis` (0, 1, 2: x, y, z)
  // through their centroid, as one undoable step (the panel's typed turn, a constraint file's "rotate"); a
  // group without vertices, an axis out of range or an angle beyond ten whole turns (or NaN) changes
  // nothing. A turn of more than max_turn_step_degrees is taken in equal steps, each solved before the next,
  // as `arap deform --frames` does: a half turn solved at once can end in a crumpled minimum. Another edit
  // first completes the turn at once; undo and redo stop it where it is.
  void turn_group(int group, int axis, double degrees);
  static constexpr double max_turn_step_degrees = 30, max_turn_degrees = 3600;
  // A stepped turn in progress: (the step being solved, the steps); nullopt when there is none.
  std::optional<std::pair<int, int>> turn_progress() const;
  // Grows (`rings` > 0) or shrinks (< 0) the current paint tool's region, the fixed vertices or the current
  // handle group, by that many rings of the mesh's edges, as one undoable step. A ring grown takes only free
  // vertices (a new handle stays where it is); a ring shrunk frees the region's vertices that have an edge
  // out of it. Linear in the mesh for any number of rings (INT_MAX fills the free part the region touches).
  // Any other tool changes nothing; false when nothing changed.
  bool grow_region(int rings);
  void clear_constraints();
  void reset_pose();
  bool undo();
  bool redo();
  void frame_mesh();
  // The axis that appears up and that orbits turn about; the view is framed again from its default.
  void set_view_up(const ViewBasis& basis);
  const ViewBasis& view_up() const { return camera_.basis(); }
  void set_constraints(const arap::Constraints& c);  // the file's groups, renumbered 0, 1, ...; throws for bad indices
  arap::Constraints constraints() const;
  // The file the mesh was read from (null: none), so that an export in its format keeps what it holds, and
  // its vertex colours are shown.
  void set_source(std::shared_ptr<const arap::SourceFile> source);
  // OBJ, OFF or PLY by extension (arap::save_pose); says how it was written, for the status line.
  std::string export_pose(const std::string& path) const;
  void set_solver_options(const arap::SolverOptions& o);
  EditSession session() const;
  // Takes `s` over (an undoable step) and shows its pose without iterating; throws arap::Error for sizes
  // or roles that do not fit this mesh.
  void restore_session(const EditSession& s);
  // Changes whenever session() would return something else: a new pose, constraints or settings.
  std::uint64_t session_version() const { return display_version_ + request_id_; }
  const arap::SolverOptions& solver_options() const { return options_; }

  // Display.
  const arap::Mesh& mesh() const { return mesh_; }
  // The pose as the GPU takes it: 3 floats per vertex in render_frame() coordinates.
  const std::vector<float>& positions() const { return display_; }
  const RenderFrame& render_frame() const { return worker_.frame(); }
  // Changes whenever positions() does (the renderer recomputes normals only then).
  std::uint64_t positions_version() const { return display_version_; }
  // The newest request posted to the solver (0 before any): a pose with this id answers the last input.
  std::uint64_t request_id() const { return request_id_; }
  // The profiler's view of the worker thread (SolverWorker::record_spans, take_spans).
  void record_solver_spans(bool on) { worker_.record_spans(on); }
  // Each settled solve's start pose and constraints to PREFIX.off / PREFIX.json (SolverWorker::record_settled).
  void record_settled_solves(const std::string& prefix) { worker_.record_settled(prefix); }
  // SolverWorker::set_settle_threads and set_interacting (the window's frame loop, frame_pacing.h).
  void set_settle_threads(int extra) { worker_.set_settle_threads(extra); }
  void set_interacting(bool on) { worker_.set_interacting(on); }
  std::vector<SolverSpan> take_solver_spans() { return worker_.take_spans(); }
  const std::vector<uint32_t>& flags() const { return flags_; }
  Camera camera() const { return camera_.camera(); }
  int viewport_width() const { return width_; }
  int viewport_height() const { return height_; }
  const PublishedPose* last_pose() const { return have_pose_ ? &pose_ : nullptr; }
  // Seconds since the last input that posted a request (a drag step, a paint, an option); 0 before any.
  double seconds_since_input() const;
  // From the last input to the arrival of its settled pose, once it has arrived (else negative).
  double settle_seconds() const { return settle_seconds_; }
  // Every settle time so far (seconds), for the exit summary.
  const std::vector<double>& settle_history() const { return settle_history_; }
  bool solver_busy() const { return worker_.busy() || dirty_; }
  // Takes the solver's news; true once it is idle with nothing left to post, its last pose taken.
  bool poll_settled();
  bool wait_solver(double timeout_seconds);  // poll_settled() until true, or false after the timeout
  const std::string& solver_error() const { return error_; }
  double solver_iterations_per_second() const { return iterations_per_second_; }
  // The world axis (0, 1, 2) a drag or turn is locked to (X, Y or Z while dragging), or -1.
  int axis_lock() const { return axis_lock_; }
  // The locked axis's line through the grabbed point, as two window points across the viewport (for the
  // panel to draw); nullopt without a lock.
  std::optional<std::pair<glm::dvec2, glm::dvec2>> axis_line() const;
  // While ctrl + left-drag boxes vertices in a paint tool: the box's corners in pixels (the press, the cursor).
  std::optional<std::pair<glm::dvec2, glm::dvec2>> selection_box() const;
  // While it draws a lasso instead (`lasso`): the outline so far, from the press to the cursor; else empty.
  std::vector<glm::dvec2> selection_lasso() const;
  int handle_groups() const { return state_.groups; }
  int current_group() const { return group_; }
  // The painted regions' sizes, as the panel shows them (counted whenever the roles change).
  int fixed_count() const { return fixed_count_; }
  int group_size(int group) const {
    return group >= 0 && group < static_cast<int>(group_sizes_.size()) ? group_sizes_[static_cast<std::size_t>(group)] : 0;
  }
  const char* solver_phase() const { return worker_.phase(); }
  // The rigidity heat map (key H): free vertices coloured by E_i / A_i from 0 (rigid) to the scale.
  void set_rigidity_map(bool on);
  bool rigidity_map() const { return rigidity_map_; }
  double rigidity_scale() const { return rigidity_fixed_ > 0 ? rigidity_fixed_ : rigidity_auto_; }  // the scale's top now
  // A fixed top of the colour scale, or 0 for the 99th percentile of the shown pose.
  void set_rigidity_scale(double top);
  double rigidity_scale_fixed() const { return rigidity_fixed_; }
  // The file's colours (key V): its vertex colours on the free vertices, over its texture and its face colours
  // on the surface (the renderer's DrawSettings::texture and face_colours); on from the start where the file
  // has any. The heat map, while on, takes their place.
  bool has_vertex_colours() const { return source_ != nullptr && source_->colours.rows() == mesh_.vertex_count(); }
  bool has_face_colours() const { return source_ != nullptr && source_->face_colours.rows() == mesh_.triangle_count(); }
  bool has_texture() const {
    return source_ != nullptr && source_->texture != nullptr && source_->corner_uvs.rows() == mesh_.triangle_count();
  }
  bool has_file_colours() const { return has_vertex_colours() || has_face_colours() || has_texture(); }
  void set_file_colours(bool on);
  bool file_colours() const { return file_colours_; }
  bool face_colours_shown() const { return file_colours_ && has_face_colours() && !rigidity_map_; }
  bool texture_shown() const { return file_colours_ && has_texture() && !rigidity_map_; }
  // Symmetric editing (key M): painting also paints each vertex's mirror images across the plane through the
  // rest mesh's centre normal to the world axis across which it is most symmetric (the view's right axis where
  // that pairs every vertex), and a mouse drag or turn of a group moves its vertices beyond the plane from the
  // grab by the mirror image of the motion.
  void set_mirror(bool on);
  bool mirror() const { return mirror_; }
  const MirrorMap& mirror_map() const { return mirror_map_; }  // built when symmetric editing is first turned on
  // A press, a hover or a brush within this many pixels of a visible vertex takes it where the ray
  // under the cursor misses (a thin tip, whose triangles the ray passes by) or finds no handle.
  double pick_radius = 6.0;
  double brush_radius = 24.0;  // pixels, or with surface_brush a fraction of the bounding-box diagonal x 1000
  bool surface_brush = false;  // select by distance on the surface (3D) instead of on the screen
  bool box_through = false;    // a ctrl + drag box takes the vertices behind the surface too
  bool lasso = false;          // a ctrl + drag draws a free outline (key L) instead of a box
  bool wireframe = false;
  bool ui_wants_mouse = false;  // set by the app from ImGui
  bool ui_wants_keyboard = false;

 private:
  struct State {
    std::vector<int> role;   // per vertex: 0 free, 1 fixed, 2 + g handle of group g
    arap::Positions target;  // per vertex target, meaningful for handles
    int groups = 1;
  };
  struct Snapshot {
    State state;
    arap::Positions pose;
  };
  void push_undo();
  void restore(const Snapshot& s);
  bool step(std::deque<Snapshot>& from, std::deque<Snapshot>& to);
  void paint_at(double x, double y);
  // Gives vertex v the role (a new handle's target where the vertex is now); false if it had it.
  bool assign_role(int v, int role);
  // assign_role for v and, with symmetric editing, for its mirror images.
  bool paint_vertex(int v, int role);
  void build_mirror_map();
  int paint_role() const;  // the role the paint tool gives
  // The vertices drawn inside the box of the two pixel corners, or inside the closed outline (even-odd),
  // in front of the eye: those in view, or with box_through every one.
  void box_select(const glm::dvec2& a, const glm::dvec2& b);
  void lasso_select(const std::vector<glm::dvec2>& outline);
  template <class Inside>
  void select_inside(const glm::dvec2& lo, const glm::dvec2& hi, const Inside& inside);
  void refresh_flags();
  int fixed_count_ = 0;
  std::vector<int> group_sizes_;
  void post(bool reset, const std::optional<arap::Positions>& start, bool hold);
  glm::dvec2 project(const glm::dvec3& p) const;
  // The dragged group's targets for the cursor at (x, y): moved or turned from where the press grabbed it.
  void move_group(double x, double y);
  // pick_ at (x, y), or the nearest visible `wanted` vertex within pick_radius where that finds none.
  std::optional<PickHit> pick_near(double x, double y, const std::function<bool(int)>& wanted) const;

  arap::Mesh mesh_;
  std::shared_ptr<const arap::SourceFile> source_;
  PickFunction pick_;
  SolverWorker worker_;
  OrbitCamera camera_;
  arap::SolverOptions options_;
  State state_;
  int group_ = 0;  // the group that handle painting adds to
  Tool tool_ = Tool::drag;
  std::vector<float> display_;
  std::uint64_t display_version_ = 0;
  arap::Positions exact_;
  std::vector<uint32_t> flags_;
  std::vector<int> corner_of_;  // per vertex, a triangle it is a corner of (-1 for an unreferenced one)
  int width_ = 1280, height_ = 720;
  double mouse_x_ = 0, mouse_y_ = 0;
  double diagonal_ = 1.0;  // of the rest mesh's bounding box
  int hovered_ = -1;
  bool hover_pending_ = false;
  // Gestures.
  enum class Gesture { none, orbit, pan, paint, box, drag, rotate } gesture_ = Gesture::none;
  glm::dvec2 box_from_{0.0};  // where a box selection was pressed
  std::vector<glm::dvec2> lasso_;  // a lasso's outline while it is drawn
  int drag_group_ = -1;
  int axis_lock_ = -1;  // during a drag or turn: 0, 1, 2 for the world x, y, z axis; -1 for none
  glm::dvec3 grab_point_{0.0}, grab_normal_{0.0}, grab_centroid_{0.0};
  double grab_angle_ = 0;
  arap::Positions grab_targets_;
  double last_x_ = 0, last_y_ = 0;
  std::deque<Snapshot> undo_, redo_;
  bool dirty_ = false;
  struct TurnSteps {
    int group = 0, axis = 0, steps = 1, done = 0;
    double degrees = 0;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    arap::Positions from;  // the targets before the turn
  };
  std::optional<TurnSteps> turn_steps_;
  void apply_turn_step(int k);  // the turning group's targets k steps of the way
  void finish_turn();           // the rest of a stepped turn at once
  std::uint64_t request_id_ = 0;
  std::chrono::steady_clock::time_point input_time_{};
  double settle_seconds_ = -1;
  std::vector<double> settle_history_;
  PublishedPose pose_;
  bool have_pose_ = false;
  std::string error_;
  double iterations_per_second_ = 0;
  bool rigidity_map_ = false;
  bool file_colours_ = false;
  bool mirror_ = false;
  MirrorMap mirror_map_;
  Eigen::Vector3d mirror_basis_ = Eigen::Vector3d::Zero();  // the view's right axis the map was chosen for
  std::vector<double> rigidity_;  // of the shown pose, while the map is on
  double rigidity_auto_ = 0;   // the 99th percentile of rigidity_, computed when a pose arrives
  double rigidity_fixed_ = 0;
};

}  // namespace engine

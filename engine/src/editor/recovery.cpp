#include "engine/editor/recovery.h"

#include <fmt/chrono.h>
#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "arap/atomic_write.h"
#include "arap/json_text.h"
#include "arap/mesh_io.h"

namespace engine {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path default_recovery_path() {
  if (const char* p = std::getenv("ARAP_RECOVERY"); p != nullptr && *p != '\0') return p;
  if (const char* s = std::getenv("XDG_STATE_HOME"); s != nullptr && *s != '\0') return fs::path(s) / "arap/recovery.json";
  const char* home = std::getenv("HOME");
  return fs::path(home != nullptr && *home != '\0' ? home : "/tmp") / ".local/state/arap/recovery.json";
}

fs::path pose_path_of(const fs::path& recovery) {
  fs::path p = recovery;
  p.replace_extension(".pose.ply");
  return p;
}

namespace {

json solver_json(const arap::SolverOptions& o) {
  return {{"energy", arap::to_string(o.energy)},          {"weights", arap::to_string(o.weights)},
          {"acceleration", arap::to_string(o.acceleration)}, {"history", o.history},
          {"tolerance", o.tolerance},                      {"max_iterations", o.max_iterations},
          {"threads", o.threads},                          {"smoothness", o.smoothness}};
}

}  // namespace

void save_recovery(const fs::path& path, const Recovery& r, const arap::Triangles& triangles) {
  const EditSession& s = r.session;
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  if (ec) throw arap::Error(fmt::format("{}: cannot create the folder: {}", path.parent_path().string(), ec.message()));
  const fs::path pose = pose_path_of(path);
  arap::save_mesh(pose, arap::Mesh{s.pose, triangles});
  json doc = {{"format", "arap-recovery"}, {"version", 1},     {"saved", r.saved},
              {"mesh", r.mesh},            {"vertices", s.pose.rows()}, {"groups", s.groups},
              {"solver", solver_json(s.options)}, {"view", {{"up", r.up}}}, {"pose", pose.filename().string()}};
  json fixed = json::array(), handles = json::array();
  for (std::size_t v = 0; v < s.role.size(); ++v) {
    if (s.role[v] == 1) fixed.push_back(v);
    if (s.role[v] >= 2) {
      const auto row = static_cast<Eigen::Index>(v);
      handles.push_back({{"vertex", v}, {"group", s.role[v] - 2}, {"position", {s.target(row, 0), s.target(row, 1), s.target(row, 2)}}});
    }
  }
  doc["fixed"] = std::move(fixed);
  doc["handles"] = std::move(handles);
  arap::write_atomically(path, doc.dump() + "\n");
}

Recovery load_recovery(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw arap::Error(fmt::format("{}: cannot open the recovery file", path.string()));
  const std::string name = path.string();
  const json doc = arap::parse_json(std::string(std::istreambuf_iterator<char>(in), {}), name);
  const auto fail = [&](const std::string& what) { throw arap::Error(fmt::format("{}: {}", name, what)); };
  if (!doc.is_object() || doc.value("format", "") != "arap-recovery") fail("not an arap recovery file");
  if (doc.value("version", 0) != 1) fail("only version 1 of the recovery file is known");
  const auto field = [&](const char* key, json::value_t type) -> const json& {
    if (!doc.contains(key) || (doc[key].type() != type && !(type == json::value_t::number_integer && doc[key].is_number_unsigned())))
      fail(fmt::format("'{}' is missing or has the wrong type", key));
    return doc[key];
  };
  Recovery r;
  r.mesh = field("mesh", json::value_t::string).get<std::string>();
  r.saved = doc.value("saved", "");
  const long long n = field("vertices", json::value_t::number_integer).get<long long>();
  const fs::path pose_file = path.parent_path() / field("pose", json::value_t::string).get<std::string>();
  const arap::LoadedMesh pose = arap::load_mesh(pose_file);
  if (pose.mesh.vertex_count() != n)
    fail(fmt::format("{} has {} vertices, the recovery file says {}", pose_file.string(), pose.mesh.vertex_count(), n));
  EditSession& s = r.session;
  s.pose = pose.mesh.positions;
  s.target = s.pose;
  s.role.assign(static_cast<std::size_t>(n), 0);
  s.groups = field("groups", json::value_t::number_integer).get<int>();
  if (s.groups < 1 || s.groups > n + 1) fail(fmt::format("{} handle groups", s.groups));
  const auto vertex = [&](const json& j, const std::string& where) {
    if (!j.is_number_integer() || j.get<long long>() < 0 || j.get<long long>() >= n)
      fail(fmt::format("{}: not a vertex index of the {} vertices", where, n));
    return j.get<int>();
  };
  const json& fixed = field("fixed", json::value_t::array);
  for (std::size_t k = 0; k < fixed.size(); ++k) s.role[static_cast<std::size_t>(vertex(fixed[k], fmt::format("fixed[{}]", k)))] = 1;
  const json& handles = field("handles", json::value_t::array);
  for (std::size_t k = 0; k < handles.size(); ++k) {
    const json& h = handles[k];
    const std::string where = fmt::format("handles[{}]", k);
    if (!h.is_object() || !h.contains("vertex") || !h.contains("group") || !h.contains("position")) fail(where + ": needs vertex, group and position");
    const int v = vertex(h["vertex"], where);
    if (!h["group"].is_number_integer() || h["group"].get<long long>() < 0 || h["group"].get<long long>() >= s.groups)
      fail(fmt::format("{}: group is not in 0..{}", where, s.groups - 1));
    const json& p = h["position"];
    if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
      fail(where + ": position must be [x, y, z]");
    s.role[static_cast<std::size_t>(v)] = 2 + h["group"].get<int>();
    s.target.row(v) << p[0].get<double>(), p[1].get<double>(), p[2].get<double>();
  }
  const json& o = field("solver", json::value_t::object);
  const auto text = [&](const char* key) {
    if (!o.contains(key) || !o[key].is_string()) fail(fmt::format("solver.{} is missing", key));
    return o[key].get<std::string>();
  };
  const auto number = [&](const char* key) {
    if (!o.contains(key) || !o[key].is_number()) fail(fmt::format("solver.{} is missing", key));
    return o[key].get<double>();
  };
  if (!arap::parse_energy(text("energy"), s.options.energy)) fail("solver.energy is unknown");
  if (!arap::parse_weights(text("weights"), s.options.weights)) fail("solver.weights is unknown");
  if (!arap::parse_acceleration(text("acceleration"), s.options.acceleration)) fail("solver.acceleration is unknown");
  s.options.history = static_cast<int>(number("history"));
  s.options.tolerance = number("tolerance");
  s.options.max_iterations = static_cast<int>(number("max_iterations"));
  s.options.threads = static_cast<int>(number("threads"));
  s.options.smoothness = number("smoothness");
  if (doc.contains("view")) {
    const json& view = field("view", json::value_t::object);
    if (!view.contains("up") || !view["up"].is_string()) fail("view.up is missing");
    r.up = view["up"].get<std::string>();
    try {
      parse_up_axis(r.up);
    } catch (const std::invalid_argument& e) {
      fail(fmt::format("view.up: {}", e.what()));
    }
  }
  return r;
}

void remove_recovery(const fs::path& path) {
  std::error_code ec;
  fs::remove(pose_path_of(path), ec);
  fs::remove(path, ec);
}

void Autosave::update(const Editor& editor, const std::string& mesh_path) {
  const auto now = std::chrono::steady_clock::now();
  const std::uint64_t version = editor.session_version();
  const std::string up = up_axis_name(editor.view_up());
  if (&editor == saved_editor_ && version == saved_version_ && up == saved_up_) return;
  if (now - last_ < interval_) return;
  if (writer_.joinable()) finish();  // the last write is long done at this interval; this only joins it
  Recovery r;
  r.mesh = mesh_path.empty() ? std::string() : fs::absolute(mesh_path).string();
  r.saved = fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", fmt::gmtime(std::chrono::system_clock::to_time_t(std::chrono::system_clock::now())));
  r.session = editor.session();
  r.up = up;
  saved_editor_ = &editor;
  saved_version_ = version;
  saved_up_ = up;
  last_ = now;
  writer_ = std::thread([this, r = std::move(r), triangles = editor.mesh().triangles] {
    try {
      save_recovery(path_, r, triangles);
    } catch (const std::exception& e) {
      pending_error_ = e.what();
    }
  });
}

void Autosave::finish() {
  if (!writer_.joinable()) return;
  writer_.join();
  ++saves_;
  error_ = pending_error_;
  pending_error_.clear();
}

}  // namespace engine

#include "arap/constraints.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "arap/atomic_write.h"
#include "arap/json_text.h"
#include "arap/mesh_io.h"

namespace arap {

using nlohmann::json;

std::vector<int> Constraints::handle_vertices() const {
  std::vector<int> v;
  v.reserve(handles.size());
  for (const HandleTarget& h : handles) v.push_back(h.vertex);
  return v;
}

Positions Constraints::handle_positions() const {
  Positions p(static_cast<Eigen::Index>(handles.size()), 3);
  for (std::size_t h = 0; h < handles.size(); ++h) p.row(static_cast<Eigen::Index>(h)) = handles[h].position.transpose();
  return p;
}

Eigen::Vector3d RigidMotion::apply(const Eigen::Vector3d& rest, double t) const {
  return centre + Eigen::AngleAxisd(t * radians, axis) * (rest - centre) + t * translate;
}

Positions Constraints::handle_positions_at(double t, const Positions& rest) const {
  if (t == 1) return handle_positions();
  Positions p(static_cast<Eigen::Index>(handles.size()), 3);
  for (std::size_t h = 0; h < handles.size(); ++h) {
    const HandleTarget& target = handles[h];
    const Eigen::Vector3d from = rest.row(target.vertex).transpose();
    p.row(static_cast<Eigen::Index>(h)) = (target.motion >= 0 ? motions[static_cast<std::size_t>(target.motion)].apply(from, t)
                                                              : Eigen::Vector3d(from + t * (target.position - from)))
                                              .transpose();
  }
  return p;
}

namespace {

int vertex_index(const json& j, int vertex_count, const std::string& where) {
  if (!j.is_number_integer()) throw Error(fmt::format("{}: must be a vertex index (an integer), found {}", where, j.dump()));
  const auto v = j.get<long long>();
  if (v < 0 || v >= vertex_count)
    throw Error(fmt::format("{}: vertex {} is out of range (the mesh has {} vertices)", where, v, vertex_count));
  return static_cast<int>(v);
}

Eigen::Vector3d finite_vector(const json& p, const std::string& where) {
  if (!p.is_array() || p.size() != 3) throw Error(fmt::format("{}: must be [x, y, z]", where));
  Eigen::Vector3d x;
  for (int a = 0; a < 3; ++a) {
    const json& c = p[static_cast<std::size_t>(a)];
    if (!c.is_number()) throw Error(fmt::format("{}[{}]: must be a number, found {}", where, a, c.dump()));
    x[a] = c.get<double>();
    if (!std::isfinite(x[a])) throw Error(fmt::format("{}[{}]: must be finite", where, a));
  }
  return x;
}

void require_keys(const json& object, std::initializer_list<const char*> keys, const std::string& where) {
  for (auto item = object.begin(); item != object.end(); ++item)
    if (const std::string& key = item.key(); std::none_of(keys.begin(), keys.end(), [&](const char* k) { return key == k; })) {
      std::string expected;
      for (auto k = keys.begin(); k != keys.end(); ++k)
        expected += fmt::format("{}'{}'", k == keys.begin() ? "" : k + 1 == keys.end() ? " or " : ", ", *k);
      throw Error(fmt::format("{}: unknown key '{}' (expected {})", where, key, expected));
    }
}

// The group of a handle entry: the editor numbers its groups 0, 1, ..., so more than one per vertex means nothing.
int group_of(const json& entry, int vertex_count, const std::string& where) {
  if (!entry.contains("group")) return 0;
  const json& g = entry["group"];
  if (!g.is_number_integer() || g.get<long long>() < 0 || g.get<long long>() >= std::max(vertex_count, 1))
    throw Error(fmt::format("{}.group: must be an integer from 0 to {}, found {}", where, std::max(vertex_count, 1) - 1, g.dump()));
  return g.get<int>();
}

RigidMotion parse_motion(const json& h, const std::vector<int>& vertices, const Positions& rest, const std::string& where) {
  RigidMotion m;
  if (h.contains("translate")) m.translate = finite_vector(h["translate"], where + ".translate");
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (int v : vertices) centroid += rest.row(v).transpose() / static_cast<double>(vertices.size());
  m.centre = centroid;
  if (!h.contains("rotate")) return m;
  const json& r = h["rotate"];
  const std::string at = where + ".rotate";
  if (!r.is_object() || !r.contains("axis") || !r.contains("degrees"))
    throw Error(fmt::format("{}: must be an object with 'axis' and 'degrees' (and optionally 'centre')", at));
  require_keys(r, {"axis", "degrees", "centre"}, at);
  const Eigen::Vector3d axis = finite_vector(r["axis"], at + ".axis");
  const double length = axis.stableNorm();  // an axis of 1e300s is a direction too
  if (!(length > 0)) throw Error(fmt::format("{}.axis: must be a non-zero direction", at));
  m.axis = axis / length;
  if (!r["degrees"].is_number()) throw Error(fmt::format("{}.degrees: must be a number, found {}", at, r["degrees"].dump()));
  const double degrees = r["degrees"].get<double>();
  if (!std::isfinite(degrees)) throw Error(fmt::format("{}.degrees: must be finite", at));
  m.radians = degrees * (EIGEN_PI / 180.0);
  if (r.contains("centre")) m.centre = finite_vector(r["centre"], at + ".centre");
  return m;
}

}  // namespace

Constraints parse_constraints(const std::string& text, const Positions& rest, const std::string& name) {
  const int vertex_count = static_cast<int>(rest.rows());
  const json doc = parse_json(text, name);
  if (!doc.is_object()) throw Error(fmt::format("{}: must be a JSON object with 'fixed' and 'handles'", name));
  require_keys(doc, {"fixed", "handles"}, name);
  Constraints c;
  std::vector<char> fixed(static_cast<std::size_t>(std::max(vertex_count, 0)), 0);
  if (doc.contains("fixed")) {
    const json& f = doc["fixed"];
    if (!f.is_array()) throw Error(fmt::format("{}: 'fixed' must be an array of vertex indices", name));
    for (std::size_t k = 0; k < f.size(); ++k) {
      const int v = vertex_index(f[k], vertex_count, fmt::format("{}: fixed[{}]", name, k));
      if (!fixed[static_cast<std::size_t>(v)]) c.fixed.push_back(v);
      fixed[static_cast<std::size_t>(v)] = 1;
    }
  }
  if (!doc.contains("handles")) return c;
  const json& hs = doc["handles"];
  if (!hs.is_array()) throw Error(fmt::format("{}: 'handles' must be an array of {{\"vertex\", \"position\"}}", name));
  std::vector<char> seen(fixed.size(), 0);
  const auto add_handle = [&](const json& index, const std::string& index_at, const std::string& where) {
    const int v = vertex_index(index, vertex_count, index_at);
    if (fixed[static_cast<std::size_t>(v)])
      throw Error(fmt::format("{}: vertex {} is also fixed (a vertex is fixed or a handle, not both)", where, v));
    if (seen[static_cast<std::size_t>(v)]) throw Error(fmt::format("{}: vertex {} is already a handle", where, v));
    seen[static_cast<std::size_t>(v)] = 1;
    return v;
  };
  for (std::size_t k = 0; k < hs.size(); ++k) {
    const std::string where = fmt::format("{}: handles[{}]", name, k);
    const json& h = hs[k];
    if (h.is_object() && h.contains("vertex") && h.contains("position")) {
      require_keys(h, {"vertex", "position", "group"}, where);
      HandleTarget t;
      t.vertex = add_handle(h["vertex"], where + ".vertex", where);
      t.position = finite_vector(h["position"], where + ".position");
      t.group = group_of(h, vertex_count, where);
      c.handles.push_back(t);
      continue;
    }
    if (!h.is_object() || !h.contains("vertices"))
      throw Error(fmt::format("{}: must be an object with 'vertex' and 'position', or with 'vertices' and a 'translate' or "
                              "'rotate' for the group",
                              where));
    require_keys(h, {"vertices", "translate", "rotate", "group"}, where);
    const json& vs = h["vertices"];
    if (!vs.is_array() || vs.empty()) throw Error(fmt::format("{}.vertices: must be a non-empty array of vertex indices", where));
    std::vector<int> vertices;
    for (std::size_t i = 0; i < vs.size(); ++i) {
      const std::string at = fmt::format("{}.vertices[{}]", where, i);
      vertices.push_back(add_handle(vs[i], at, at));
    }
    const RigidMotion motion = parse_motion(h, vertices, rest, where);
    const int group = group_of(h, vertex_count, where);
    for (int v : vertices) {
      const Eigen::Vector3d from = rest.row(v).transpose(), target = motion.apply(from);
      // Every point on the way (deform --frames) lies within this distance of the origin.
      const double reach = motion.centre.stableNorm() + (from - motion.centre).stableNorm() + motion.translate.stableNorm();
      if (!target.allFinite() || !std::isfinite(reach))
        throw Error(fmt::format("{}: the motion takes vertex {} to a non-finite position", where, v));
      c.handles.push_back({v, target, group, static_cast<int>(c.motions.size())});
    }
    c.motions.push_back(motion);
  }
  return c;
}

Constraints load_constraints(const std::filesystem::path& path, const Positions& rest) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  return parse_constraints(text.str(), rest, path.string());
}

void save_constraints(const std::filesystem::path& path, const Constraints& c) {
  // The editor's one path field serves meshes, constraints and screenshots: a name that is not .json is
  // most likely the open mesh's, which the JSON would replace.
  if (lowercase_extension(path) != ".json")
    throw Error(fmt::format("{}: constraints are written as JSON: choose a name ending in .json", path.string()));
  json doc;
  doc["fixed"] = c.fixed;
  doc["handles"] = json::array();
  for (const HandleTarget& h : c.handles)
    doc["handles"].push_back(
        {{"vertex", h.vertex}, {"position", {h.position.x(), h.position.y(), h.position.z()}}, {"group", h.group}});
  write_atomically(path, doc.dump(1) + "\n");
}

}  // namespace arap

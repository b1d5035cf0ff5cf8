#include "arap/constraints.h"

#include <fmt/format.h>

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

namespace {

int vertex_index(const json& j, int vertex_count, const std::string& where) {
  if (!j.is_number_integer()) throw Error(fmt::format("{}: must be a vertex index (an integer), found {}", where, j.dump()));
  const auto v = j.get<long long>();
  if (v < 0 || v >= vertex_count)
    throw Error(fmt::format("{}: vertex {} is out of range (the mesh has {} vertices)", where, v, vertex_count));
  return static_cast<int>(v);
}

}  // namespace

Constraints parse_constraints(const std::string& text, int vertex_count, const std::string& name) {
  const json doc = parse_json(text, name);
  if (!doc.is_object()) throw Error(fmt::format("{}: must be a JSON object with 'fixed' and 'handles'", name));
  for (const auto& [key, value] : doc.items())
    if (key != "fixed" && key != "handles")
      throw Error(fmt::format("{}: unknown key '{}' (expected 'fixed' and 'handles')", name, key));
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
  if (doc.contains("handles")) {
    const json& hs = doc["handles"];
    if (!hs.is_array()) throw Error(fmt::format("{}: 'handles' must be an array of {{\"vertex\", \"position\"}}", name));
    std::vector<char> seen(fixed.size(), 0);
    for (std::size_t k = 0; k < hs.size(); ++k) {
      const std::string where = fmt::format("{}: handles[{}]", name, k);
      const json& h = hs[k];
      if (!h.is_object() || !h.contains("vertex") || !h.contains("position"))
        throw Error(fmt::format("{}: must be an object with 'vertex' and 'position'", where));
      for (const auto& [key, value] : h.items())
        if (key != "vertex" && key != "position") throw Error(fmt::format("{}: unknown key '{}'", where, key));
      HandleTarget t;
      t.vertex = vertex_index(h["vertex"], vertex_count, where + ".vertex");
      if (fixed[static_cast<std::size_t>(t.vertex)])
        throw Error(fmt::format("{}: vertex {} is also fixed (a vertex is fixed or a handle, not both)", where, t.vertex));
      if (seen[static_cast<std::size_t>(t.vertex)])
        throw Error(fmt::format("{}: vertex {} is already a handle", where, t.vertex));
      seen[static_cast<std::size_t>(t.vertex)] = 1;
      const json& p = h["position"];
      if (!p.is_array() || p.size() != 3) throw Error(fmt::format("{}.position: must be [x, y, z]", where));
      for (int a = 0; a < 3; ++a) {
        if (!p[static_cast<std::size_t>(a)].is_number())
          throw Error(
              fmt::format("{}.position[{}]: must be a number, found {}", where, a, p[static_cast<std::size_t>(a)].dump()));
        t.position[a] = p[static_cast<std::size_t>(a)].get<double>();
        if (!std::isfinite(t.position[a])) throw Error(fmt::format("{}.position[{}]: must be finite", where, a));
      }
      c.handles.push_back(t);
    }
  }
  return c;
}

Constraints load_constraints(const std::filesystem::path& path, int vertex_count) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("{}: cannot open: {}", path.string(), std::strerror(errno)));
  std::ostringstream text;
  text << in.rdbuf();
  return parse_constraints(text.str(), vertex_count, path.string());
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
    doc["handles"].push_back({{"vertex", h.vertex}, {"position", {h.position.x(), h.position.y(), h.position.z()}}});
  write_atomically(path, doc.dump(1) + "\n");
}

}  // namespace arap

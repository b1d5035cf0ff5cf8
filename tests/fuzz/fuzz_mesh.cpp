// libFuzzer target for one mesh reader (ARAP_FUZZ_FORMAT: obj, off, ply or stl). Any input either parses
// into a mesh whose indices are in range and whose coordinates are finite, or throws arap::Error; then the
// statistics of `arap info` and the renderer's normals' fans (each triangle one pair in each corner's
// list) run on it, and for a small mesh the solver builds and solves a few iterations
// with one of the methods and energies (which may refuse it with arap::Error, never crash); the rest pose
// written into a copy of the file reads back as the same mesh. Anything else
// is a bug the fuzzer reports.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "arap/diagnostics.h"
#include "arap/mesh_io.h"
#include "arap/solver.h"
#include "engine/render/normal_fans.h"

namespace {

void require(bool ok) {
  if (!ok) std::abort();  // a broken invariant: the fuzzer saves the input
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  arap::LoadedMesh loaded;
  try {
    loaded = arap::parse_mesh(bytes, arap::MeshFormat::ARAP_FUZZ_FORMAT, "fuzz");
  } catch (const arap::Error&) {
    return 0;
  }
  const arap::Mesh& m = loaded.mesh;
  require(m.vertex_count() > 0 && m.triangle_count() > 0);
  require(m.positions.allFinite());
  require((m.triangles.array() >= 0).all() && (m.triangles.array() < m.vertex_count()).all());
  arap::compute_stats(m);
  {
    const engine::NormalFans fans = engine::normal_fans(m);
    require(fans.offsets.size() == static_cast<std::size_t>(m.vertex_count()) + 1 && fans.offsets.back() == fans.entries.size());
    std::size_t pairs = 0;
    for (int v = 0; v < m.vertex_count(); ++v) {
      const std::uint32_t begin = fans.offsets[static_cast<std::size_t>(v)], end = fans.offsets[static_cast<std::size_t>(v) + 1];
      require(begin <= end && (begin == end || (fans.entries[begin] & engine::fan_start) != 0));
      for (std::uint32_t q = begin; q < end; ++q) {
        require((fans.entries[q] & ~engine::fan_start) < static_cast<std::uint32_t>(m.vertex_count()));
        pairs += q > begin && (fans.entries[q] & engine::fan_start) == 0;
      }
    }
    require(pairs == 3 * static_cast<std::size_t>(m.triangle_count()));
  }
  if (loaded.source != nullptr) {
    // The rest pose written into a copy of the file reads back as the same mesh, exactly.
    const arap::LoadedMesh back =
        arap::parse_mesh(arap::pose_into_source(*loaded.source, m, m.positions), arap::MeshFormat::ARAP_FUZZ_FORMAT, "back");
    require((back.mesh.positions.array() == m.positions.array()).all());
    require(back.mesh.triangles.rows() == m.triangles.rows() && (back.mesh.triangles.array() == m.triangles.array()).all());
  }
  if (m.vertex_count() > 300) return 0;
  try {
    arap::SolverOptions o;
    o.max_iterations = 4;
    o.acceleration = arap::accelerations[size % std::size(arap::accelerations)];  // none, anderson, newton, two-level, hybrid, lbfgs
    // Each method with each energy (six methods, three energies): smooth rotations add the rotation field's
    // factor and its step, which degenerate cells reach as much as the global step does.
    o.energy = arap::energies[size / std::size(arap::accelerations) % std::size(arap::energies)];
    arap::Solver solver(m, o);
    const int last = m.vertex_count() - 1;
    solver.set_constraints({0}, {last});
    arap::Positions target = m.positions.row(last);
    target(0, 0) += 1.0;
    solver.set_targets(target);
    const arap::SolveResult r = solver.solve();
    require(r.positions.allFinite());
  } catch (const arap::Error&) {
  }
  return 0;
}

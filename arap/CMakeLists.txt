# The mathematics: mesh, mesh I/O, diagnostics, generators (and, next, the ARAP solver). Eigen only in its
# public interface; the I/O uses tinyobjloader and fmt privately.
add_library(arap_core
  src/diagnostics.cpp
  src/generate.cpp
  src/generate_cactus.cpp
  src/constraints.cpp
  src/io/atomic_write.cpp
  src/io/mesh_io.cpp
  src/io/raw_mesh.cpp
  src/io/read_obj.cpp
  src/io/read_off.cpp
  src/io/read_ply.cpp
  src/io/read_stl.cpp
  src/io/text_lines.cpp
  src/cells.cpp
  src/factor.cpp
  src/rotation.cpp
  src/ordering.cpp
  src/solver.cpp
  src/subdivide.cpp
  src/thread_pool.cpp
  src/weights.cpp
)
target_include_directories(arap_core PUBLIC include PRIVATE src)
find_package(Threads REQUIRED)
target_link_libraries(arap_core PUBLIC Eigen3::Eigen PRIVATE metis tinyobjloader::tinyobjloader_double fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)

# The mathematics: mesh, mesh I/O, diagnostics, generators, constraints files and the ARAP solver. Eigen
# and nlohmann/json (json_text.h) in its public interface; tinyobjloader, fmt, METIS and stb_image privately.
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
  src/io/texture_image.cpp
  src/json_text.cpp
  src/cells.cpp
  src/coarse.cpp
  src/factor.cpp
  src/rotation.cpp
  src/rotation_batch.cpp
  src/ordering.cpp
  src/solver.cpp
  src/anderson.cpp
  src/lbfgs.cpp
  src/subdivide.cpp
  src/thread_pool.cpp
  src/weights.cpp
)
target_include_directories(arap_core PUBLIC include PRIVATE src)
# Vec4 (simd.h) is passed by value only inside this library, between functions of one instruction set:
# GCC's note that AVX changes how such values are passed does not apply.
target_compile_options(arap_core PRIVATE -Wno-psabi)
find_package(Threads REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)
target_include_directories(arap_core PRIVATE /usr/include/stb)
target_link_libraries(arap_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE metis tinyobjloader::tinyobjloader_double fmt::fmt Threads::Threads ${STB_LIBRARY})
# The kernels (simd.h): loops over lanes for the vectoriser, fused multiply-adds allowed. Targets that
# compile these sources again (the ThreadSanitizer tests) take ARAP_KERNEL_OPTIONS.
set(arap_kernel_options -fopenmp-simd -fno-math-errno -ffp-contract=fast)
set_source_files_properties(src/anderson.cpp src/cells.cpp src/coarse.cpp src/factor.cpp src/lbfgs.cpp src/rotation_batch.cpp
  PROPERTIES COMPILE_OPTIONS "${arap_kernel_options}")
set(ARAP_KERNEL_OPTIONS ${arap_kernel_options} -Wno-psabi PARENT_SCOPE)

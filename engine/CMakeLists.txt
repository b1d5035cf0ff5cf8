# The real-time application: the thin Vulkan layer (vk/), the renderer (render/), the editor (editor/).
find_package(Vulkan REQUIRED)
find_package(glm REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)
find_package(glfw3 3.3 REQUIRED)
find_library(IMGUI_LIBRARY imgui REQUIRED)

add_library(arap_engine
  src/vk/barrier.cpp
  src/vk/check.cpp
  src/vk/context.cpp
  src/vk/pipeline.cpp
  src/vk/resources.cpp
  src/editor/app.cpp
  src/editor/editor.cpp
  src/editor/mirror.cpp
  src/editor/orbit_camera.cpp
  src/editor/profiler.cpp
  src/editor/recovery.cpp
  src/editor/script.cpp
  src/editor/solver_worker.cpp
  src/render/camera.cpp
  src/render/heat_map.cpp
  src/render/mesh_renderer.cpp
  src/render/normal_fans.cpp
  src/render/target.cpp
  src/render/offscreen.cpp
  src/render/swapchain.cpp
  src/render/window.cpp
)
target_include_directories(arap_engine PUBLIC include PRIVATE /usr/include/stb /usr/include/imgui /usr/include/imgui/backends)
target_compile_definitions(arap_engine PRIVATE ARAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(arap_engine PUBLIC arap_core Vulkan::Vulkan glm::glm arap_shader_headers Threads::Threads PRIVATE fmt::fmt ${IMGUI_LIBRARY} ${STB_LIBRARY} glfw nlohmann_json::nlohmann_json)
target_link_libraries(arap_engine PUBLIC glfw)
# Vulkan structs are initialised as {VK_STRUCTURE_TYPE_...} with the rest zeroed, which is exactly what
# -Wmissing-field-initializers (part of -Wextra) objects to; everything else of -Wall -Wextra stays on.
target_compile_options(arap_engine PRIVATE -Wno-missing-field-initializers)

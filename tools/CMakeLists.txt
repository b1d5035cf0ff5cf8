add_executable(arap
  arap/main.cpp
  arap/cmd_convert.cpp
  arap/cmd_bench.cpp
  arap/cmd_bench_render.cpp
  arap/cmd_deform.cpp
  arap/cmd_edit.cpp
  arap/cmd_profile.cpp
  arap/cmd_generate.cpp
  arap/cmd_info.cpp
  arap/cmd_render.cpp
)
target_include_directories(arap PRIVATE arap)
target_link_libraries(arap PRIVATE arap_core arap_engine CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt)
# The executable lives at build/arap, the path the README and the scripts name.
set_target_properties(arap PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_compile_definitions(arap PRIVATE ARAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

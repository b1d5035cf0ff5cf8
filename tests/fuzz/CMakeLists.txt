# libFuzzer targets (clang only; configured by tools/fuzz with -DARAP_FUZZ=ON, which builds nothing else):
# one per mesh reader (and the normals' fans), the constraint files and the editor scripts, under ASan and UBSan.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "ARAP_FUZZ needs clang (tools/fuzz configures it)")
endif()

function(arap_fuzz_target name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE arap_core)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

# With the renderer's normals' fans (normal_fans.cpp needs only the mesh), which every mesh opened meets.
foreach(format obj off ply stl)
  arap_fuzz_target(fuzz_${format} fuzz_mesh.cpp ${PROJECT_SOURCE_DIR}/engine/src/render/normal_fans.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE ARAP_FUZZ_FORMAT=${format})
  target_include_directories(fuzz_${format} PRIVATE ${PROJECT_SOURCE_DIR}/engine/include)
endforeach()
arap_fuzz_target(fuzz_constraints fuzz_constraints.cpp)
# The script parser alone, without the rest of the engine (its headers only: GLFW's key codes, GLM).
find_package(glm REQUIRED)
arap_fuzz_target(fuzz_script fuzz_script.cpp ${PROJECT_SOURCE_DIR}/engine/src/editor/script.cpp)
target_include_directories(fuzz_script PRIVATE ${PROJECT_SOURCE_DIR}/engine/include)
target_link_libraries(fuzz_script PRIVATE fmt::fmt glm::glm)

find_package(GTest REQUIRED)
include(GoogleTest)

# Every suite knows where the sources are (assets/) and where the executable is.
function(arap_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE arap_core GTest::gtest_main fmt::fmt nlohmann_json::nlohmann_json)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE ARAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             ARAP_EXECUTABLE="$<TARGET_FILE:arap>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json")
endfunction()

arap_test(arap_mesh_tests
  arap/mesh_io_test.cpp
  arap/mesh_errors_test.cpp
  arap/pose_export_test.cpp
  arap/vertex_colours_test.cpp
  arap/face_colours_test.cpp
  arap/texture_test.cpp
  arap/diagnostics_test.cpp
  arap/generate_test.cpp
  arap/real_meshes_test.cpp
)
arap_test(arap_solver_tests
  arap/anderson_test.cpp
  arap/cells_test.cpp
  arap/coarse_test.cpp
  arap/constraints_test.cpp
  arap/factor_test.cpp
  arap/huge_pages_test.cpp
  arap/rotation_test.cpp
  arap/rigidity_test.cpp
  arap/smooth_rotations_test.cpp
  arap/solver_faults_test.cpp
  arap/solver_test.cpp
  arap/thread_pool_test.cpp
)
# The cells, factor, thread pool and rotation-batch tests reach internal headers (and their Vec4, see arap/CMakeLists.txt on -Wpsabi).
target_include_directories(arap_solver_tests PRIVATE ${PROJECT_SOURCE_DIR}/arap/src)
target_compile_options(arap_solver_tests PRIVATE -Wno-psabi)
arap_test(arap_cli_tests tools/cli_test.cpp)
add_dependencies(arap_cli_tests arap)
target_include_directories(arap_cli_tests PRIVATE /usr/include/stb)
target_link_libraries(arap_cli_tests PRIVATE ${STB_LIBRARY} arap_engine)

# Vulkan tests: lavapipe, validation layers on (the fixture fails a test on any message).
arap_test(arap_render_tests engine/render_test.cpp)
target_link_libraries(arap_render_tests PRIVATE arap_engine ${STB_LIBRARY})
target_include_directories(arap_render_tests PRIVATE /usr/include/stb)
arap_test(arap_raster_tests engine/raster_test.cpp)
target_link_libraries(arap_raster_tests PRIVATE arap_engine ${STB_LIBRARY})
target_include_directories(arap_raster_tests PRIVATE /usr/include/stb)

# The tests that need a display: each runs on an X server of its own (xvfb-run -a retries the next display
# when two start at once), so CTest runs them side by side, each with its own timeout and name in the report.
find_program(XVFB_RUN xvfb-run REQUIRED)
function(arap_display_tests target prefix timeout)
  set_target_properties(${target} PROPERTIES CROSSCOMPILING_EMULATOR "${XVFB_RUN};-a;-s;-screen 0 1280x1024x24 -noreset")
  gtest_discover_tests(${target} TEST_PREFIX ${prefix} DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "VK_DRIVER_FILES=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json" TIMEOUT ${timeout})
endfunction()
add_executable(arap_window_tests engine/window_test.cpp)
target_link_libraries(arap_window_tests PRIVATE arap_engine glfw GTest::gtest_main)
arap_display_tests(arap_window_tests engine.window. 120)

# The editor's gestures, with a CPU pick and no window; its frame pacing; the normals' fans.
arap_test(arap_editor_state_tests engine/editor_state_test.cpp engine/frame_pacing_test.cpp engine/heat_map_test.cpp
          engine/normal_fans_test.cpp engine/profiler_test.cpp)
target_link_libraries(arap_editor_state_tests PRIVATE arap_engine)

arap_test(arap_worker_tests engine/worker_test.cpp)
target_link_libraries(arap_worker_tests PRIVATE arap_engine)
target_include_directories(arap_worker_tests PRIVATE ${PROJECT_SOURCE_DIR}/arap/src)  # thread_pool.h

# The same worker tests under ThreadSanitizer, in every build: the solver library and the worker are
# compiled again with -fsanitize=thread (a sanitizer must instrument all the code that shares data).
option(ARAP_TSAN_TESTS "Build and run the worker tests under ThreadSanitizer too" ON)
if(ARAP_TSAN_TESTS AND NOT ARAP_SANITIZE)
  get_target_property(arap_core_sources arap_core SOURCES)
  list(TRANSFORM arap_core_sources PREPEND ${PROJECT_SOURCE_DIR}/arap/)
  add_executable(arap_worker_tests_tsan engine/worker_test.cpp arap/thread_pool_test.cpp
                 ${PROJECT_SOURCE_DIR}/engine/src/editor/solver_worker.cpp ${arap_core_sources})
  target_include_directories(arap_worker_tests_tsan PRIVATE ${PROJECT_SOURCE_DIR}/arap/include ${PROJECT_SOURCE_DIR}/arap/src
                             ${PROJECT_SOURCE_DIR}/engine/include /usr/include/stb)
  target_compile_options(arap_worker_tests_tsan PRIVATE -fsanitize=thread -g -O1 ${ARAP_KERNEL_OPTIONS})
  target_link_options(arap_worker_tests_tsan PRIVATE -fsanitize=thread)
  target_link_libraries(arap_worker_tests_tsan PRIVATE Eigen3::Eigen tinyobjloader::tinyobjloader_double fmt::fmt
                        nlohmann_json::nlohmann_json metis Threads::Threads ${STB_LIBRARY} GTest::gtest_main)
  add_test(NAME tsan.worker COMMAND arap_worker_tests_tsan)
  set_tests_properties(tsan.worker PROPERTIES ENVIRONMENT "TSAN_OPTIONS=halt_on_error=1 second_deadlock_stack=1" TIMEOUT 600)
endif()

# The editor, scripted, under Xvfb.
add_executable(arap_editor_tests engine/editor_test.cpp)
target_link_libraries(arap_editor_tests PRIVATE arap_engine GTest::gtest_main ${STB_LIBRARY} nlohmann_json::nlohmann_json)
target_include_directories(arap_editor_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} /usr/include/stb)
target_compile_definitions(arap_editor_tests PRIVATE ARAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ARAP_EXECUTABLE="$<TARGET_FILE:arap>")
add_dependencies(arap_editor_tests arap)
arap_display_tests(arap_editor_tests engine.editor. 300)

# tools/mutations.txt names code by its text: an edit that changes a mutated line must update the mutation.
add_test(NAME tools.mutations_apply COMMAND ${PROJECT_SOURCE_DIR}/tools/mutate --check)
set_tests_properties(tools.mutations_apply PROPERTIES TIMEOUT 120)

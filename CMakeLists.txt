cmake_minimum_required(VERSION 3.25)
project(arap VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(ARAP_WERROR "Treat warnings as errors" OFF)
# tools/fuzz: only the core library and the libFuzzer targets, instrumented for coverage, ASan and UBSan.
option(ARAP_FUZZ "Build the libFuzzer targets (clang) instead of the project" OFF)
set(ARAP_SANITIZE "" CACHE STRING "Sanitizers to build with: 'address,undefined' or 'thread'")
set(ARAP_NO_SANITIZE "" CACHE STRING "Checks of ARAP_SANITIZE to leave out, for -fno-sanitize= (tools/sanitize)")

add_compile_options(-Wall -Wextra)
if(ARAP_WERROR)
  add_compile_options(-Werror)
endif()
if(ARAP_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  # Under the sanitizers' instrumentation clang cannot vectorize the kernels' `omp simd` loops and says so
  # for each; this build is for finding bugs, not for speed.
  add_compile_options(-Wno-pass-failed)
  add_link_options(-fsanitize=address,undefined)
endif()
if(ARAP_SANITIZE)
  # Debug information comes from the build type or CMAKE_CXX_FLAGS (tools/sanitize: -g1, line tables only,
  # which is what the reports need and compiles faster).
  add_compile_options(-fsanitize=${ARAP_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${ARAP_SANITIZE})
  if(ARAP_NO_SANITIZE)
    add_compile_options(-fno-sanitize=${ARAP_NO_SANITIZE})
    add_link_options(-fno-sanitize=${ARAP_NO_SANITIZE})
  endif()
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tinyobjloader REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(Threads REQUIRED)

# build/arap is the executable, so the library builds under build/lib/arap.
add_subdirectory(arap lib/arap)
if(ARAP_FUZZ)
  add_subdirectory(tests/fuzz fuzz)
  return()
endif()
add_subdirectory(shaders)
add_subdirectory(engine)
add_subdirectory(tools)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

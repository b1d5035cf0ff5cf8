# Every shader is compiled to SPIR-V by glslangValidator at build time and embedded as a C array
# (build/shaders/NAME.spv.h, array NAME_spv), so a binary runs from any folder. A shader error fails the build.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

set(ARAP_SHADERS normals.comp mesh.vert mesh.frag pick.comp pick_resolve.comp project.comp raster.comp raster_large.comp
                 raster_thin.comp
                 tiles.comp shade.comp mesh_textured.vert mesh_textured.frag)
set(ARAP_SHADER_HEADERS)
foreach(shader ${ARAP_SHADERS})
  string(REPLACE "." "_" name ${shader})
  set(header ${CMAKE_CURRENT_BINARY_DIR}/${name}.spv.h)
  add_custom_command(
    OUTPUT ${header}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 --quiet --vn ${name}_spv
            -I${CMAKE_CURRENT_SOURCE_DIR} -o ${header} ${CMAKE_CURRENT_SOURCE_DIR}/${shader}
    DEPENDS ${shader} shared.h ray_triangle.glsl raster.glsl shading.glsl
    COMMENT "glslangValidator ${shader}"
    VERBATIM)
  list(APPEND ARAP_SHADER_HEADERS ${header})
endforeach()
# mesh.frag again with the face colours, which read gl_PrimitiveID (only where the device allows it).
set(header ${CMAKE_CURRENT_BINARY_DIR}/mesh_faces_frag.spv.h)
add_custom_command(
  OUTPUT ${header}
  COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 --quiet --vn mesh_faces_frag_spv -DFACE_COLOURS
          -I${CMAKE_CURRENT_SOURCE_DIR} -o ${header} ${CMAKE_CURRENT_SOURCE_DIR}/mesh.frag
  DEPENDS mesh.frag shared.h shading.glsl
  COMMENT "glslangValidator mesh.frag -DFACE_COLOURS"
  VERBATIM)
list(APPEND ARAP_SHADER_HEADERS ${header})
add_custom_target(arap_shaders DEPENDS ${ARAP_SHADER_HEADERS})

# Consumers include "normals_comp.spv.h" and "shared.h".
add_library(arap_shader_headers INTERFACE)
add_dependencies(arap_shader_headers arap_shaders)
target_include_directories(arap_shader_headers INTERFACE ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})

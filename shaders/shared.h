// Structs that cross the C++ / GLSL boundary, included by both (niagara's habit): one definition, so the
// layouts cannot drift apart. std430 / push-constant rules: vec4 and mat4 only, scalars grouped by four.
#ifndef ARAP_SHADERS_SHARED_H
#define ARAP_SHADERS_SHARED_H

#ifdef __cplusplus
#include <cstdint>
#include <glm/glm.hpp>
namespace engine::gpu {
using glm::mat4;
using glm::vec4;
using uint = std::uint32_t;
#endif

// Per-vertex state bits (the flags buffer), and the colours they select.
#define VERTEX_FIXED 1u
#define VERTEX_HANDLE 2u
#define VERTEX_HOVERED 4u
#define VERTEX_SELECTED 8u
// A colour of its own (the rigidity heat map) instead of the surface's: R, G, B in bits 8-15, 16-23, 24-31.
#define VERTEX_COLOURED 16u

// Descriptor bindings (set 0) of each compute pass, and how many it has. The C++ side writes the sets by
// these names, the shaders declare their buffers by them: a binding cannot be matched by hand. The hot
// passes read through texel buffers and write through storage texel buffers, not storage buffers:
// llvmpipe turns a storage-buffer access into a loop over the SIMD lanes with a branch per lane and
// component, and a texel fetch into one vector gather (docs/PERFORMANCE.md: about half the time).
#define NORMALS_BINDING_POSITIONS 0
#define NORMALS_BINDING_OFFSETS 1
#define NORMALS_BINDING_FANS 2
#define NORMALS_BINDING_NORMALS 3
#define NORMALS_BINDINGS 4
#define NORMALS_FAN_START 0x80000000u  // engine::fan_start (normal_fans.h)
#define PICK_BINDING_POSITIONS 0
#define PICK_BINDING_TRIANGLES 1
#define PICK_BINDING_NEAREST 2
#define PICK_BINDINGS 3
#define RESOLVE_BINDING_POSITIONS 0
#define RESOLVE_BINDING_TRIANGLES 1
#define RESOLVE_BINDING_NEAREST 2
#define RESOLVE_BINDING_RESULT 3
#define RESOLVE_BINDINGS 4
// The compute raster (project.comp, raster.comp, raster_large.comp, raster_thin.comp) and shade.frag.
#define PROJECT_BINDING_POSITIONS 0
#define PROJECT_BINDING_SCREEN 1
#define PROJECT_BINDING_CLIP 2
#define PROJECT_BINDINGS 3
#define RASTER_BINDING_SCREEN 0
#define RASTER_BINDING_CLIP 1
#define RASTER_BINDING_TRIANGLES 2
#define RASTER_BINDING_VISIBILITY 3
#define RASTER_BINDING_LARGE 4
#define RASTER_BINDING_DISPATCH 5
#define RASTER_BINDING_TILE_LIST 6
#define RASTER_BINDING_SHADE_DISPATCH 7
#define RASTER_BINDING_VISIBILITY_READ 8  // the visibility buffer as two words per pixel, for tiles.comp
#define RASTER_BINDINGS 9
#define SHADE_BINDING_VISIBILITY 0
#define SHADE_BINDING_TRIANGLES 1
#define SHADE_BINDING_POSITIONS 2
#define SHADE_BINDING_NORMALS 3
#define SHADE_BINDING_FLAGS 4
#define SHADE_BINDING_COLOUR 5
#define SHADE_BINDING_TILE_LIST 6
#define SHADE_BINDING_DISPATCH 7
#define SHADE_BINDING_FACE_COLOURS 8
#define SHADE_BINDING_UVS 9      // each triangle's corners' texture coordinates: 3 rg32f texels (NaN: untextured)
#define SHADE_BINDING_TEXTURE 10  // the texture, a combined image sampler
#define SHADE_BINDINGS 11
// The hardware raster's one set: the face colours, which the fragment shader reads by gl_PrimitiveID.
#define DRAW_BINDING_FACE_COLOURS 0
#define DRAW_BINDINGS 1
// mesh_textured.vert's set, one a frame: it draws each triangle's three corners apart (no index buffer), so
// that they carry their own texture coordinates, reading the vertices from texel buffers.
#define TEXTURED_BINDING_TRIANGLES 0
#define TEXTURED_BINDING_POSITIONS 1
#define TEXTURED_BINDING_NORMALS 2
#define TEXTURED_BINDING_FLAGS 3
#define TEXTURED_BINDING_FACE_COLOURS 4
#define TEXTURED_BINDING_UVS 5
#define TEXTURED_BINDING_TEXTURE 6
#define TEXTURED_BINDINGS 7

// Vertex inputs of mesh.vert: one vertex buffer binding per location.
#define MESH_INPUT_POSITION 0
#define MESH_INPUT_NORMAL 1
#define MESH_INPUT_FLAGS 2

// Timestamp query slots within a frame; frame f's slots start at f * QUERIES_PER_FRAME.
#define QUERY_NORMALS_BEGIN 0
#define QUERY_NORMALS_END 1
#define QUERY_MESH_BEGIN 2
#define QUERY_MESH_END 3
#define QUERY_PICK_BEGIN 4
#define QUERY_PICK_END 5
#define QUERY_RASTER_BEGIN 6
#define QUERY_RASTER_END 7
#define QUERY_OVERLAY_BEGIN 8
#define QUERY_OVERLAY_END 9
#define QUERIES_PER_FRAME 10

// Local sizes of the compute shaders.
#define NORMALS_GROUP 64
#define PICK_GROUP 64
#define PROJECT_GROUP 64
#define RASTER_GROUP 64
// The image is shaded in SHADE_TILE squares, only those where a triangle won a pixel (tiles.comp),
// one invocation per pixel. (llvmpipe runs both sides of every branch, so a shade pass over every pixel
// would pay the full shading for the background too.)
#define SHADE_TILE 8
#define TILES_GROUP 64
// raster.comp walks a triangle's box whole when the box holds at most THIN_RATIO times the pixels the
// row-by-row walk of raster_thin.comp would test; a thinner triangle goes to raster_thin.comp.
#define THIN_RATIO 4.0
// raster_large.comp: a workgroup covers a LARGE_BLOCK x LARGE_BLOCK pixel block at a time; each large
// triangle is LARGE_SPLITS work items (every LARGE_SPLITS-th row of blocks), so that one triangle filling
// the screen still runs on every core. At most LARGE_MAX_GROUPS workgroups stride over the work items:
// on lavapipe each workgroup costs about a microsecond, whatever it does.
#define LARGE_BLOCK 8
#define LARGE_SPLITS 8u
#define LARGE_MAX_GROUPS 512u
// At most this many workgroups of shade.comp stride over the tile list.
#define SHADE_MAX_GROUPS 65535u
// The visibility buffer's empty key (no triangle): both words all ones.
#define VISIBILITY_EMPTY 0xffffffffu

struct DrawConstants {
  mat4 view_projection;
  vec4 eye;          // xyz: camera position (for the headlight)
  vec4 key_light;    // xyz: the highlight's offset from the eye's direction (headlight in shading.glsl)
  vec4 base_colour;  // rgb of the surface; a: 1 shaded, 0 flat colour (the wireframe)
  uint face_colours;  // 1: the surface takes each triangle's colour (rgba8, by triangle) instead of rgb
  uint pad0, pad1, pad2;
};

// project.comp, raster.comp and raster_large.comp.
struct RasterConstants {
  mat4 view_projection;
  uint count;  // vertices (project.comp) or triangles (raster.comp)
  uint width, height;
  uint large_threshold;  // pixels above which a box is not walked whole, and a row-by-row walk goes to raster_large.comp
};

// shade.comp: the ray through pixel coordinates (x, y) (centres at +0.5) is eye + t (d0 + x dx + y dy).
struct ShadeConstants {
  vec4 eye;        // xyz
  vec4 key_light;  // xyz: as DrawConstants
  vec4 d0, dx, dy;
  vec4 base_colour;  // rgb
  vec4 wire_colour;  // rgb
  uint width, height;
  uint bgra;  // 1: the target's bytes are B, G, R, A
  uint pad0;
};

// An indirect dispatch and the count of the list it covers: raster.comp appends the triangles it leaves
// to raster_large.comp (entry = triangle << 1 | part, part 1 the second half of a triangle that the near
// plane clips into a quad), tiles.comp the tiles that shade.comp shades. Workgroups stride over the list.
struct DispatchArgs {
  uint x, y, z;
  uint count;  // entries appended
};
// The two lists raster.comp appends to, each with the indirect dispatch that walks it: the large triangles
// (raster_large.comp) from the front of the list buffer, the thin ones (raster_thin.comp) from its back.
struct RasterDispatch {
  DispatchArgs large;
  DispatchArgs thin;
};

struct NormalsConstants {
  uint count;  // vertices
  uint pad0, pad1, pad2;
};

struct PickConstants {
  vec4 origin;     // xyz: ray origin
  vec4 direction;  // xyz: ray direction (not necessarily unit)
  uint triangle_count;
  uint pad0, pad1, pad2;
};

// What pick_resolve.comp writes: the nearest hit of the ray, or hit = 0.
struct PickResult {
  uint hit;
  uint triangle;
  uint vertex;  // the triangle's corner nearest the hit point
  uint pad0;
  vec4 barycentric;  // xyz: weights of the triangle's corners 0, 1, 2
  vec4 position;     // xyz: hit point; w: ray parameter t
};

#ifdef __cplusplus
}  // namespace engine::gpu
#endif
#endif

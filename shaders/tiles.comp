#version 450
// Lists the shade tiles where a triangle won a pixel, for the indirect dispatch of shade.comp: one
// invocation per tile reads its pixels of the visibility buffer. (The raster passes marking the tiles
// they touched instead cost more than the rest of raster.comp together on lavapipe: a store in a loop.)
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = TILES_GROUP) in;
layout(binding = RASTER_BINDING_VISIBILITY_READ) uniform usamplerBuffer visibility;  // rg32ui: triangle, depth
layout(std430, binding = RASTER_BINDING_TILE_LIST) writeonly buffer TileList { uint tile_list[]; };
layout(std430, binding = RASTER_BINDING_SHADE_DISPATCH) buffer Dispatch { DispatchArgs args; };
layout(push_constant) uniform Constants { RasterConstants pc; };

void main() {
  uint tile = gl_GlobalInvocationID.x;
  if (tile >= pc.count) return;
  uint tiles_x = (pc.width + SHADE_TILE - 1) / SHADE_TILE;
  uvec2 origin = uvec2(tile % tiles_x, tile / tiles_x) * SHADE_TILE;
  uvec2 end = min(origin + SHADE_TILE, uvec2(pc.width, pc.height));
  bool covered = false;
  for (uint y = origin.y; y < end.y && !covered; ++y)
    for (uint x = origin.x; x < end.x && !covered; ++x) covered = texelFetch(visibility, int(y * pc.width + x)).y != VISIBILITY_EMPTY;
  if (!covered) return;
  uint i = atomicAdd(args.count, 1u);
  tile_list[i] = tile;
  if (i < SHADE_MAX_GROUPS) atomicAdd(args.x, 1u);
}

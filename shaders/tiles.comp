#version 450
// Lists the shade tiles a triangle touched (raster.comp and raster_large.comp mark them), for the
// indirect dispatch of shade.comp.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = TILES_GROUP) in;
layout(std430, binding = RASTER_BINDING_TILES) readonly buffer Tiles { uint tiles[]; };
layout(std430, binding = RASTER_BINDING_TILE_LIST) writeonly buffer TileList { uint tile_list[]; };
layout(std430, binding = RASTER_BINDING_SHADE_DISPATCH) buffer Dispatch { DispatchArgs args; };
layout(push_constant) uniform Constants { RasterConstants pc; };

void main() {
  uint tile = gl_GlobalInvocationID.x;
  if (tile >= pc.count || tiles[tile] == 0u) return;
  uint i = atomicAdd(args.count, 1u);
  tile_list[i] = tile;
  if (i < SHADE_MAX_GROUPS) atomicAdd(args.x, 1u);
}

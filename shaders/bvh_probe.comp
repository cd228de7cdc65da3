#version 460
// `bvh_probe` (tests only): the nearest hit of each ray of a buffer through
// the ground truth's BVH, and the base colour there, written back for tests
// to compare with src/trace/bvh.rs's traversal and the rasterised passes.
#include "bvh.glsl"

layout(local_size_x = 64) in;
// Per ray: origin (xyz), then direction (xyz).
layout(set = 1, binding = 8, std430) readonly buffer Rays { vec4 rays[]; };
// Per ray: (triangle slot, t as bits, u as bits, v as bits), then the base
// colour (factor × texture × vertex colour, RGBA, as bits); slot ~0u: a miss.
layout(set = 1, binding = 9, std430) writeonly buffer Hits { uvec4 hits[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (2u * i >= hits.length()) return;
    BvhHit h;
    bool found = bvh_intersect(rays[2u * i].xyz, rays[2u * i + 1u].xyz, 3.4e38, false, h);
    hits[2u * i] = found ? uvec4(h.slot, floatBitsToUint(h.t), floatBitsToUint(h.u), floatBitsToUint(h.v)) : uvec4(~0u, 0u, 0u, 0u);
    hits[2u * i + 1u] = found ? floatBitsToUint(trace_base_color(h.slot, h.u, h.v)) : uvec4(0u);
}

#version 460
// `ism`: imperfect shadow maps (Ritschel et al. 2008) of SII's VPLs. One
// invocation per VPL renders the VPL's paraboloid map (ism.glsl) from its
// own subset of the scene's points, the nearest distance per texel, then
// fills the map's holes by pull-push: each coarser level the mean of its
// valid children (pull), then every empty texel its parent's value (push),
// so that a map of sparse points becomes a closed surface. A texel no point
// reaches at any level stays +∞ (nothing occludes there).
//
// An invocation owns its map (in `ism_maps`, with its pyramid): no atomics
// and no barriers, which on lavapipe cost more than the projection itself
// (a workgroup per VPL with shared-memory atomics and a barrier per level
// took 2-4× as long). Sizes are powers of two: texel coordinates by shifts
// and masks (lavapipe divides one lane at a time).
#include "sii.glsl"
#include "ism.glsl"

layout(local_size_x = 64) in;

// The scene's points (xyz; w unused: one 16-byte load a point, where three
// 4-byte loads took longer on lavapipe; src/passes/ism.rs).
layout(set = 1, binding = 10, std430) readonly buffer IsmPoints { vec4 ism_points[]; };
// Per VPL, ism_map_texels() floats: its map, then the pull's coarser levels.
layout(set = 1, binding = 11, std430) buffer IsmMapsOut { float ism_maps_out[]; };
layout(push_constant) uniform IsmPush {
    // Points in the set, points per VPL, and N mod the set's size.
    uint points;
    uint points_per_vpl;
    uint vpl_step;
    uint _pad0;
} push;

#define EMPTY uintBitsToFloat(0x7f800000u) // +∞

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= frame.vpl_count) return;
    uint size = frame.ism_size;
    uint map = i * ism_map_texels();
    for (uint t = 0u; t < size * size; ++t) ism_maps_out[map + t] = EMPTY;
    Vpl v = sii_vpl(int(i));
    if (max(v.flux.r, max(v.flux.g, v.flux.b)) > 0.0) {
        vec3 n = normalize(v.normal);
        vec3 t, b;
        tangent_basis(n, t, b);
        // The VPL's subset: points i + N·j (mod the set's size) for j <
        // points_per_vpl. The points are in random order, and the subsets
        // are disjoint while the set holds N × points_per_vpl of them.
        uint k = i % push.points;
        for (uint j = 0u; j < push.points_per_vpl; ++j) {
            vec3 q = ism_points[k].xyz;
            ivec2 texel;
            float d;
            if (ism_project_in(q, v.position, n, t, b, texel, d)) {
                uint at = map + (uint(texel.y) << findMSB(size)) + uint(texel.x);
                ism_maps_out[at] = min(ism_maps_out[at], d);
            }
            // k + N (mod the set's size): both terms are below it.
            k += push.vpl_step;
            if (k >= push.points) k -= push.points;
        }
    }
    // Pull: each coarser level from the one below.
    uint base = map, side = size;
    while (side > 1u) {
        uint half_side = side >> 1, next = base + side * side, shift = findMSB(half_side);
        for (uint c = 0u; c < half_side * half_side; ++c) {
            uint x = c & (half_side - 1u), y = c >> shift;
            uint child = base + ((2u * y) << findMSB(side)) + 2u * x;
            vec4 d = vec4(ism_maps_out[child], ism_maps_out[child + 1u], ism_maps_out[child + side], ism_maps_out[child + side + 1u]);
            vec4 valid = vec4(not(isinf(d)));
            float count = dot(valid, vec4(1.0));
            ism_maps_out[next + c] = count > 0.0 ? dot(mix(vec4(0.0), d, bvec4(valid)), vec4(1.0)) / count : EMPTY;
        }
        base = next;
        side = half_side;
    }
    // Push: from the level under the top down to level 0, each empty texel
    // takes its parent's value.
    while (side < size) {
        uint parent = base, parent_shift = findMSB(side);
        side <<= 1;
        base -= side * side;
        uint shift = findMSB(side);
        for (uint c = 0u; c < side * side; ++c) {
            if (isinf(ism_maps_out[base + c])) {
                uint x = c & (side - 1u), y = c >> shift;
                ism_maps_out[base + c] = ism_maps_out[parent + ((y >> 1) << parent_shift) + (x >> 1)];
            }
        }
    }
}

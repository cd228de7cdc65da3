#version 460
// `ism`: imperfect shadow maps (Ritschel et al. 2008) of SII's VPLs. One
// workgroup per VPL renders its paraboloid map (ism.glsl) from its own
// subset of the scene's points, the nearest distance per texel by an
// atomic minimum in shared memory, then fills the map's holes by
// pull-push: each coarser level the mean of its valid children (pull),
// then every empty texel the value of its parent (push), so that a map of
// sparse points becomes a closed surface. A texel no point reaches at any
// level stays +∞ (nothing occludes there).
#include "sii.glsl"
#include "ism.glsl"

#define GROUP 256u
#define MAX_SIZE 64u
// Level 0 and the pull's coarser levels (64² + 32² + … + 1 texels at most).
#define PYRAMID 5461u
layout(local_size_x = 256) in;

// The scene's points, x, y, z each (src/passes/ism.rs).
layout(set = 1, binding = 10, std430) readonly buffer IsmPoints { float ism_points[]; };
layout(set = 1, binding = 11, r32f) uniform writeonly image2D ism_atlas_out;
layout(push_constant) uniform IsmPush {
    // Points in the set, points per VPL, and N·GROUP mod the set's size.
    uint points;
    uint points_per_vpl;
    uint group_step;
    uint _pad0;
} push;

shared uint nearest_bits[MAX_SIZE * MAX_SIZE];
shared float pyramid[PYRAMID];

const uint EMPTY = 0x7f800000u; // +∞

void main() {
    uint i = gl_WorkGroupID.x;
    uint lid = gl_LocalInvocationIndex;
    uint size = frame.ism_size;
    uint texels = size * size;
    for (uint t = lid; t < texels; t += GROUP) nearest_bits[t] = EMPTY;
    barrier();
    Vpl v = sii_vpl(int(i));
    bool lights = max(v.flux.r, max(v.flux.g, v.flux.b)) > 0.0;
    if (lights) {
        vec3 n = normalize(v.normal);
        // The VPL's subset: points i + N·j (mod the set's size) for j <
        // points_per_vpl. The points are in random order, and the subsets
        // are disjoint while the set holds N × points_per_vpl of them.
        uint k = (i + frame.vpl_count * lid) % push.points;
        for (uint j = lid; j < push.points_per_vpl; j += GROUP) {
            vec3 q = vec3(ism_points[3u * k], ism_points[3u * k + 1u], ism_points[3u * k + 2u]);
            ivec2 texel;
            float d;
            if (ism_project(q, v.position, n, texel, d)) atomicMin(nearest_bits[uint(texel.y) * size + uint(texel.x)], floatBitsToUint(d));
            // k + N·GROUP (mod the set's size): both terms are below it.
            k += push.group_step;
            if (k >= push.points) k -= push.points;
        }
    }
    barrier();
    // Pull: level 0 into the pyramid, then each coarser level.
    for (uint t = lid; t < texels; t += GROUP) pyramid[t] = uintBitsToFloat(nearest_bits[t]);
    barrier();
    uint base = 0u, side = size;
    while (side > 1u) {
        uint half_side = side / 2u, next = base + side * side;
        for (uint t = lid; t < half_side * half_side; t += GROUP) {
            uint x = t % half_side, y = t / half_side;
            float sum = 0.0, count = 0.0;
            for (uint c = 0u; c < 4u; ++c) {
                float d = pyramid[base + (2u * y + (c >> 1)) * side + 2u * x + (c & 1u)];
                if (!isinf(d)) {
                    sum += d;
                    count += 1.0;
                }
            }
            pyramid[next + t] = count > 0.0 ? sum / count : uintBitsToFloat(EMPTY);
        }
        barrier();
        base = next;
        side = half_side;
    }
    // Push: from the level under the top down to level 0, each empty texel
    // takes its parent's value.
    while (side < size) {
        uint parent = base, parent_side = side;
        side *= 2u;
        base -= side * side;
        for (uint t = lid; t < side * side; t += GROUP) {
            if (isinf(pyramid[base + t])) {
                uint x = t % side, y = t / side;
                pyramid[base + t] = pyramid[parent + (y / 2u) * parent_side + x / 2u];
            }
        }
        barrier();
    }
    for (uint t = lid; t < texels; t += GROUP) {
        ivec2 texel = ivec2(t % size, t / size);
        imageStore(ism_atlas_out, ism_atlas_texel(i, texel), vec4(pyramid[t], 0.0, 0.0, 0.0));
    }
}

#version 460
// `ism`: imperfect shadow maps (Ritschel et al. 2008) of SII's VPLs. Each
// VPL's paraboloid map (ism.glsl) is rendered from its own subset of the
// scene's points, the nearest distance per texel; a point with all three
// of its siblings in a 2x2 block nearer by more than the gap threshold is
// a background point seen through a gap in a sparse occluder, and is
// dropped; then the holes are filled by pull-push: each coarser level the
// mean of its valid children (pull), then every empty texel the bilinear
// interpolation of the valid texels of the level above (push), tagged with
// the level its value came from (ism.glsl's ism_texel), which the lookup's
// bias grows with. A texel no point reaches at any level stays +∞
// (nothing occludes there).
//
// ISM_THREADS invocations render one VPL's map (a specialization constant,
// src/passes/ism.rs: 1 on a CPU device, where atomics and barriers cost
// more than the projection itself and a workgroup's 64 invocations take
// 64 VPLs; 64 on a GPU, a workgroup per VPL, the points and the texels
// strided over its invocations). Both write the same bits: the minimum is
// an atomicMin of the distances' bits (non-negative floats order as their
// bits), every pull and push texel is computed by one invocation from the
// level before, behind a barrier. Sizes are powers of two: texel
// coordinates by shifts and masks (lavapipe divides one lane at a time).
#include "sii.glsl"
#include "ism.glsl"

layout(local_size_x = 64) in;
// Invocations per VPL: 1 or 64 (the workgroup).
layout(constant_id = 0) const uint ISM_THREADS = 1u;

// The scene's points (xyz; w unused: one 16-byte load a point, where three
// 4-byte loads took longer on lavapipe; src/passes/ism.rs).
layout(set = 1, binding = 10, std430) readonly buffer IsmPoints { vec4 ism_points[]; };
// Per VPL, ism_map_texels() floats (as their bits, for atomicMin): its
// map, then the pull's coarser levels.
layout(set = 1, binding = 11, std430) coherent buffer IsmMapsOut { uint ism_map_bits[]; };
layout(push_constant) uniform IsmPush {
    // Points in the set, points per VPL, and the first VPL of this
    // dispatch (a frame's maps are split into dispatches of bounded work).
    uint points;
    uint points_per_vpl;
    uint first_vpl;
    uint _pad0;
} push;

#define EMPTY uintBitsToFloat(0x7f800000u) // +∞

float map_load(uint at) {
    return uintBitsToFloat(ism_map_bits[at]);
}

void map_store(uint at, float value) {
    ism_map_bits[at] = floatBitsToUint(value);
}

// A barrier between the phases of a map its workgroup shares (none where
// one invocation owns it: then the condition folds away).
void map_barrier() {
    if (ISM_THREADS > 1u) {
        memoryBarrierBuffer();
        barrier();
    }
}

// Fills [first, first + count) with +∞, strided over the VPL's invocations.
void clear(uint first, uint count, uint lane) {
    for (uint t = lane; t < count; t += ISM_THREADS) map_store(first + t, EMPTY);
}

void main() {
    uint lane = gl_LocalInvocationID.x & (ISM_THREADS - 1u);
    uint i = push.first_vpl + gl_GlobalInvocationID.x / ISM_THREADS;
    // Uniform over a workgroup where it shares a map (one VPL).
    if (i >= frame.vpl_count) return;
    uint size = frame.ism_size, size_shift = findMSB(size);
    uint map = i * ism_map_texels();
    clear(map, size * size, lane);
    map_barrier();
    Vpl v = sii_vpl(int(i));
    if (max(v.flux.r, max(v.flux.g, v.flux.b)) > 0.0) {
        vec3 n = normalize(v.normal);
        vec3 t, b;
        tangent_basis(n, t, b);
        vec3 p_ulps = ism_ulps(v.position);
        // The VPL's subset: points (i·points_per_vpl + j) mod the set's
        // size, j < points_per_vpl: the points are in random order, so a
        // run of them is a random subset, disjoint from every other VPL's
        // while the set holds N × points_per_vpl points (the default).
        // i·points_per_vpl < 2^32: src/domain/job.rs refuses more.
        // start < points and j < points_per_vpl ≤ points (src/passes/ism.rs):
        // one subtraction wraps start + j.
        uint start = (i * push.points_per_vpl) % push.points;
        for (uint j = lane; j < push.points_per_vpl; j += ISM_THREADS) {
            uint k = start + j;
            if (k >= push.points) k -= push.points;
            vec3 q = ism_points[k].xyz;
            ivec2 texel;
            float d;
            if (ism_project_in(q, v.position, n, t, b, texel, d) && !ism_on_own_plane(q, v.position, p_ulps, n, d)) {
                uint at = map + (uint(texel.y) << size_shift) + uint(texel.x);
                float tagged = ism_texel(d, 0u);
                if (ISM_THREADS > 1u) {
                    atomicMin(ism_map_bits[at], floatBitsToUint(tagged));
                } else {
                    map_store(at, min(map_load(at), tagged));
                }
            }
        }
    }
    map_barrier();
    // Gaps: per 2x2 block, a point whose three siblings are all points
    // nearer than it by more than the gap threshold is dropped (found
    // from the unchanged map, then cleared, so that the order of blocks
    // and of invocations does not matter).
    uint half_size = size >> 1, half_shift = findMSB(half_size);
    for (uint c = lane; c < half_size * half_size; c += ISM_THREADS) {
        uint x = c & (half_size - 1u), y = c >> half_shift;
        uint child = map + ((2u * y) << size_shift) + 2u * x;
        vec4 d = vec4(map_load(child), map_load(child + 1u), map_load(child + size), map_load(child + size + 1u));
        bvec4 gap = ism_gaps(d);
        if (gap.x) map_store(child, EMPTY);
        if (gap.y) map_store(child + 1u, EMPTY);
        if (gap.z) map_store(child + size, EMPTY);
        if (gap.w) map_store(child + size + 1u, EMPTY);
    }
    map_barrier();
    // Pull: each coarser level from the one below, the mean of its valid
    // children, tagged with its level.
    uint base = map, side = size, level = 0u;
    while (side > 1u) {
        uint half_side = side >> 1, next = base + side * side, shift = findMSB(half_side);
        level += 1u;
        for (uint c = lane; c < half_side * half_side; c += ISM_THREADS) {
            uint x = c & (half_side - 1u), y = c >> shift;
            uint child = base + ((2u * y) << findMSB(side)) + 2u * x;
            vec4 d = vec4(map_load(child), map_load(child + 1u), map_load(child + side), map_load(child + side + 1u));
            vec4 valid = vec4(not(isinf(d)));
            float count = dot(valid, vec4(1.0));
            float mean = dot(mix(vec4(0.0), d, bvec4(valid)), vec4(1.0)) / max(count, 1.0);
            map_store(next + c, count > 0.0 ? ism_texel(mean, level) : EMPTY);
        }
        map_barrier();
        base = next;
        side = half_side;
    }
    // Push: from the level under the top down to level 0, each empty texel
    // takes the bilinear interpolation (weights 9, 3, 3, 1 of the four
    // parents nearest its centre) of the valid parents, tagged with the
    // coarsest level among them.
    while (side < size) {
        uint parent = base, parent_side = side, parent_shift = findMSB(side);
        side <<= 1;
        base -= side * side;
        level -= 1u;
        uint shift = findMSB(side);
        for (uint c = lane; c < side * side; c += ISM_THREADS) {
            if (!isinf(map_load(base + c))) continue;
            int x = int(c & (side - 1u)), y = int(c >> shift);
            // The parent holding this texel, and its neighbours toward it.
            int px = x >> 1, py = y >> 1;
            int nx = clamp(px + ((x & 1) == 0 ? -1 : 1), 0, int(parent_side) - 1);
            int ny = clamp(py + ((y & 1) == 0 ? -1 : 1), 0, int(parent_side) - 1);
            float values[4] = float[4](
                map_load(parent + (uint(py) << parent_shift) + uint(px)),
                map_load(parent + (uint(py) << parent_shift) + uint(nx)),
                map_load(parent + (uint(ny) << parent_shift) + uint(px)),
                map_load(parent + (uint(ny) << parent_shift) + uint(nx)));
            const float weights[4] = float[4](9.0, 3.0, 3.0, 1.0);
            float sum = 0.0, weight = 0.0;
            uint tag = 0u;
            for (int k = 0; k < 4; ++k) {
                if (isinf(values[k])) continue;
                sum += weights[k] * values[k];
                weight += weights[k];
                tag = max(tag, ism_texel_level(values[k]));
            }
            if (weight > 0.0) map_store(base + c, ism_texel(sum / weight, tag));
        }
        map_barrier();
    }
}

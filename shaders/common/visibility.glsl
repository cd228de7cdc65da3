// VPL-to-receiver visibility V(x, x_p) (SPEC §3, `--vpl-visibility`), which
// the estimators multiply each VPL's kernel by where it is positive. The
// including shader is compiled once per mode (build.rs's VARIANTS), with
// VPL_VISIBILITY defined to:
//   0 (or undefined): none, the thesis; nothing here is compiled in;
//   1 (VISIBILITY_RAYS): a shadow ray through the ground truth's BVH, set
//     2 bindings 0-5, any hit ending it; the rays cast are counted at
//     binding 6 (src/passes/visibility.rs);
//   2 (VISIBILITY_ISM): the VPL's imperfect shadow map, set 2 binding 0
//     (the buffer of maps the `ism` stage renders).
#ifndef VISIBILITY_GLSL
#define VISIBILITY_GLSL
#include "frame.glsl"

#define VISIBILITY_RAYS 1
#define VISIBILITY_ISM 2
#ifndef VPL_VISIBILITY
#define VPL_VISIBILITY 0
#endif

// Which counter the rays of a stage add to (RAY_STAGES in visibility.rs).
#define VISIBILITY_STAGE_LIGHTING 0u
#define VISIBILITY_STAGE_UPSAMPLE 1u
// Counters per stage: invocations spread their adds over them by pixel,
// so that a GPU's atomics do not all meet at one address.
#define VISIBILITY_SPREAD 32u

// llvmpipe (lavapipe) ends every loop of an invocation once all of its
// loops together have iterated 65535 times (gallivm's shared loop limiter,
// LP_MAX_TGSI_LOOP_ITERATIONS), and carries on after them: a sum over more
// VPLs, or over VPLs whose shadow rays each traverse a BVH, silently misses
// the rest. The estimators' loops count their iterations and add one here
// where a loop ended early; with rays this is counted (visibility_count),
// a render warns of any and every test fails on any.
uint vpl_loops_cut = 0u;

// Checks a loop that ran `done` of its `expected` iterations.
void vpl_loop_ran(uint done, uint expected) {
    if (done != expected) vpl_loops_cut += 1u;
}

#if VPL_VISIBILITY == VISIBILITY_RAYS
#include "loop_limit.glsl"
#define BVH_SET 2
#define BVH_BINDING 0
#include "bvh.glsl"
#include "ray_offset.glsl"

// Per stage and spread slot, a 64-bit count as (low, high) words, then
// one more: the rays not cast because an end was not finite; zeroed before
// the frame's lighting, copied back after its upsample.
layout(set = 2, binding = 6, std430) buffer VisibilityRays { uint visibility_rays[]; };
#define VISIBILITY_NON_FINITE_SLOT (2u * 2u * VISIBILITY_SPREAD)
// Then the invocations whose estimator loops lavapipe cut (vpl_loops_cut).
#define VISIBILITY_CUT_SLOT (VISIBILITY_NON_FINITE_SLOT + 2u)

// Rays this invocation cast (visibility_count adds them once).
uint visibility_rays_cast = 0u;

// V(x, x_p) by a shadow ray between the two points, each off its surface
// along its normal as the ground truth's rays are (ray_offset.glsl): 0 if
// anything opaque (alpha masks honoured) lies between them.
float vpl_visibility_ray(vec3 x, vec3 n, vec3 xp, vec3 np) {
    vec3 origin = offset_point(x, n);
    vec3 target = offset_point(xp, np);
    vec3 d = target - origin;
    float len = length(d);
    // A non-finite end (counted by offset_point: the tests fail on any)
    // or the two at one point: no ray, nothing between them.
    if (!(len > 0.0) || isinf(len)) return 1.0;
    visibility_rays_cast += 1u;
    BvhHit hit;
    return bvh_intersect(origin, d / len, len, true, hit) ? 0.0 : 1.0;
}

// Shadow rays batched per invocation. An estimator that loops over VPLs
// lists the pairs whose kernel is positive (visibility_defer) and traces a
// batch of them at once (visibility_flush), one entry per lane per step:
// traced where each kernel was evaluated, a ray ran with only the lanes of
// a SIMD row whose kernel was positive there (most of a gather's samples
// have none), and lavapipe runs a loop as long as any lane is in it. The
// estimators flush every VISIBILITY_BATCH pairs (a count the same for
// every lane: the sample or texel index), so that the list never overflows.
#define VISIBILITY_BATCH 16u
vec3 batch_contribution[VISIBILITY_BATCH];
vec3 batch_point[VISIBILITY_BATCH];
vec3 batch_normal[VISIBILITY_BATCH];
uint batch_size = 0u;

// Lists the pair (x, the VPL at xp with unit normal np) that adds
// `contribution` where the VPL is visible.
void visibility_defer(vec3 contribution, vec3 xp, vec3 np) {
    batch_contribution[batch_size] = contribution;
    batch_point[batch_size] = xp;
    batch_normal[batch_size] = np;
    batch_size += 1u;
}

// The listed contributions whose VPL x (unit normal n) sees, by a shadow
// ray each; empties the list.
vec3 visibility_flush(vec3 x, vec3 n) {
    vec3 sum = vec3(0.0);
    for (uint j = 0u; j < batch_size; ++j)
        sum += batch_contribution[j] * vpl_visibility_ray(x, n, batch_point[j], batch_normal[j]);
    batch_size = 0u;
    return sum;
}

// One more VPL of an estimator's loop passed (listed or not): the list is
// traced once VISIBILITY_BATCH have, its visible sum added to `sum`.
void visibility_step(vec3 x, vec3 n, inout uint listed, inout vec3 sum) {
    if (++listed < VISIBILITY_BATCH) return;
    sum += visibility_flush(x, n);
    listed = 0u;
}

// Adds this invocation's rays to `stage`'s counters (`key`: a pixel index).
void visibility_count(uint stage, uint key) {
    if (loop_limit_spent(visibility_rays_cast >> 31)) vpl_loops_cut += 1u;
    if (ray_non_finite_origins != 0u) {
        uint before = atomicAdd(visibility_rays[VISIBILITY_NON_FINITE_SLOT], ray_non_finite_origins);
        if (before > 0xFFFFFFFFu - ray_non_finite_origins) atomicAdd(visibility_rays[VISIBILITY_NON_FINITE_SLOT + 1u], 1u);
    }
    if (vpl_loops_cut != 0u) atomicAdd(visibility_rays[VISIBILITY_CUT_SLOT], 1u);
    if (visibility_rays_cast == 0u) return;
    uint slot = 2u * (stage * VISIBILITY_SPREAD + (key & (VISIBILITY_SPREAD - 1u)));
    uint before = atomicAdd(visibility_rays[slot], visibility_rays_cast);
    if (before > 0xFFFFFFFFu - visibility_rays_cast) atomicAdd(visibility_rays[slot + 1u], 1u);
}
#else
void visibility_count(uint stage, uint key) {}
#endif

#if VPL_VISIBILITY == VISIBILITY_ISM
#include "ism.glsl"
// The maps, as shaders/ism.comp wrote them.
layout(set = 2, binding = 0, std430) readonly buffer IsmMaps { float ism_maps[]; };

// V(x, x_p) by VPL i's imperfect shadow map: 1 where x (unit normal n) is
// no farther from the VPL than the nearest point the map holds in x's
// direction plus a bias: frame.ism_bias (m) and the depth x's own surface
// spans across the texel's footprint (its distance × the footprint's
// angle, at most 4/size rad on the paraboloid for a texel of its own
// points and 2^k times that for one the push filled from level k, × the
// tangent of x's angle to the VPL, capped at 8), without which a
// receiver's own points shadow it.
float vpl_visibility_ism(uint i, vec3 x, vec3 n, vec3 xp, vec3 np) {
    ivec2 texel;
    float distance;
    if (!ism_project(x, xp, np, texel, distance)) return 1.0;
    float nearest = ism_maps[ism_map_index(i, texel)];
    float footprint = float(1u << ism_texel_level(nearest));
    float c = clamp(dot(n, xp - x) / max(distance, 1e-30), 1e-3, 1.0);
    float slope = min(sqrt(max(1.0 - c * c, 0.0)) / c, 8.0);
    float bias = frame.ism_bias + distance * (4.0 * footprint / float(frame.ism_size)) * slope;
    return distance <= nearest + bias ? 1.0 : 0.0;
}
#endif

#endif

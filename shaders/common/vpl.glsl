// Virtual point lights of the RSM and the estimators of the indirect
// irradiance they cause (SPEC §3, §4). The including shader binds the
// G-buffer and the RSM at set 1, bindings 0–4 (and the disc offsets at 5
// when it defines USE_RSM_OFFSETS).
#ifndef VPL_GLSL
#define VPL_GLSL
#include "frame.glsl"
#include "lighting.glsl"
#include "visibility.glsl"
#include "basis.glsl"

layout(set = 1, binding = 0) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
// xyz: world position; w: patch area (m²).
layout(set = 1, binding = 2) uniform sampler2DArray rsm_position;
layout(set = 1, binding = 3) uniform sampler2DArray rsm_normal;
// rgb: Φ / Φ_unit.
layout(set = 1, binding = 4) uniform sampler2DArray rsm_flux;
#ifdef USE_RSM_OFFSETS
// Offsets (ξ1 sin 2πξ2, ξ1 cos 2πξ2) in the unit disc, one per sample.
layout(set = 1, binding = 5) uniform sampler1D rsm_offsets;
#endif

// E_p(x)/Φ_p = cosθ_p cosθ_x / (π d² + k·A_p), with d² no smaller than
// frame.vpl_min_distance2, for a VPL at xp (normal np, patch area A_p). It spreads the VPL over a Lambertian disc of area
// k·A_p (A_p its patch's area; on the disc's axis Φ/(π d² + k·A_p) is exact),
// which bounds a VPL next to the receiver (corners) where the point kernel's
// 1/d² diverges, and changes a VPL d away by a relative k·A_p/(π d²). k = 1 is
// the patch itself; the default k = 2 is deliberately conservative: it keeps
// the corner scene under the physical bound, which k = 1 misses by 0.06%.
float vpl_kernel(vec3 x, vec3 n, vec3 xp, float area, vec3 np) {
    vec3 v = x - xp;
    float d2 = dot(v, v);
    // Unit cosines from the unnormalised vector: |v·n| ≤ |v|, so both are
    // at most 1 (and 0 when x is the VPL itself).
    float inv_d = inversesqrt(max(d2, 1e-37));
    float cos_p = clamp(dot(np, v) * inv_d, 0.0, 1.0);
    float cos_x = clamp(-dot(n, v) * inv_d, 0.0, 1.0);
    float denominator = PI * max(d2, frame.vpl_min_distance2) + frame.vpl_disc_scale * area;
    return cos_p * cos_x / max(denominator, 1e-37);
}

// E_p(x) of the VPL of RSM texel `texel`, in units of Φ_unit; with rays,
// times V(x, x_p) where the kernel is positive (one shadow ray each).
vec3 vpl_irradiance(vec3 x, vec3 n, ivec3 texel) {
    vec3 flux = texelFetch(rsm_flux, texel, 0).rgb;
    if (max(flux.r, max(flux.g, flux.b)) <= 0.0) return vec3(0.0);
    vec4 position = texelFetch(rsm_position, texel, 0);
    vec3 np = texelFetch(rsm_normal, texel, 0).xyz;
    float kernel = vpl_kernel(x, n, position.xyz, position.w, np);
#if VPL_VISIBILITY == VISIBILITY_RAYS
    if (kernel > 0.0) kernel *= vpl_visibility_ray(x, n, position.xyz, normalize(np));
#endif
    return flux * kernel;
}

#if VPL_VISIBILITY == VISIBILITY_RAYS
// With rays, the batched form of `weight` × vpl_irradiance: the VPL of RSM
// texel `texel` is listed for the next visibility_flush where its kernel is
// positive.
void vpl_defer(vec3 x, vec3 n, ivec3 texel, float weight) {
    vec3 flux = texelFetch(rsm_flux, texel, 0).rgb;
    if (max(flux.r, max(flux.g, flux.b)) <= 0.0) return;
    vec4 position = texelFetch(rsm_position, texel, 0);
    vec3 np = texelFetch(rsm_normal, texel, 0).xyz;
    float kernel = vpl_kernel(x, n, position.xyz, position.w, np);
    if (kernel > 0.0) visibility_defer(weight * flux * kernel, position.xyz, normalize(np));
}
#endif

// The layer of light `li`'s RSM and the continuous texel coordinates x
// projects to, clamped to the map: a receiver outside the light's frustum
// gathers around the nearest edge (so that a disc of the map's diagonal
// still covers it all).
vec2 rsm_project(uint li, vec3 x, out uint layer) {
    layer = light_type(li) == LIGHT_DIRECTIONAL ? lights.light[li].first_layer : shadow_layer(li, x - lights.light[li].position);
    vec4 clip = map_layers.layer[layer].view_proj * vec4(x, 1.0);
    vec2 size = vec2(frame.light_map_size);
    // Behind a spot light there is no projection: the disc is centred.
    if (clip.w <= 0.0) return 0.5 * size;
    return clamp((clip.xy / clip.w * 0.5 + 0.5) * size, vec2(0.0), size);
}

// Sum of E_p(x) over the RSM rows [row_begin, row_end) of `layer`, in W units.
vec3 rsm_sum_rows(vec3 x, vec3 n, uint layer, uint row_begin, uint row_end) {
    vec3 sum = vec3(0.0);
    int width = int(frame.light_map_size.x);
    uint done = 0u;
#if VPL_VISIBILITY == VISIBILITY_RAYS
    uint listed = 0u;
    for (int t = int(row_begin); t < int(row_end); ++t)
        for (int s = 0; s < width; ++s) {
            vpl_defer(x, n, ivec3(s, t, layer), 1.0);
            done += 1u;
            visibility_step(x, n, listed, sum);
        }
    sum += visibility_flush(x, n);
#else
    for (int t = int(row_begin); t < int(row_end); ++t)
        for (int s = 0; s < width; ++s) {
            sum += vpl_irradiance(x, n, ivec3(s, t, layer));
            done += 1u;
        }
#endif
    vpl_loop_ran(done, (row_end - row_begin) * uint(width));
    return sum * frame.rsm_flux_unit;
}

#ifdef USE_RSM_OFFSETS
// The light each gather sample draws from, and the end of the run of
// samples of that light it lies in (R32G32_UINT, in the offsets' order):
// light i holds n_i of the N samples, n_i by the light budget
// (src/lights.rs), dealt so that every sub-buffer's subset holds each
// light's share to within one, and sorted by light within each subset.
layout(set = 1, binding = 6) uniform usampler1D rsm_sample_lights;

// RSM gather (Dachsbacher & Stamminger 2005): N samples drawn around x's
// projection, each from a stored offset o = ξ1 (sin 2πξ2, cos 2πξ2) in the
// unit disc, each in the RSM of its light. Every sample lands on a texel
// (N is the work done, SPEC §4):
//
// - One layer (sun, narrow spot): the sample is c + ξ1 R(φ) (sin, cos)(φ),
//   c the projection clamped to the map and R(φ) = min(r_max, the distance
//   from c to the map's edge along φ), so the disc is truncated to the map
//   direction by direction. Where c lies on an edge (x outside the light's
//   frustum), directions leaving the map are folded back in, doubling
//   their density (halving the weight) per folded axis. The density per
//   texel is fold/(2π R(φ) r), so the consistent weight 2π R² ξ1 · fold / N
//   estimates, without bias, every texel of the disc ∩ map.
// - Cube RSM (point lights, spots wider than 60°): the sample is the
//   direction α = ξ1 α_max off a = (x − light)/|x − light|, around it by φ,
//   α_max = the light's gather_radius (π: the whole sphere); its face is the major
//   axis, its texel the face's projection. The density per steradian is
//   1/(2π α_max sin α) and a texel of face area A (the light's texel_measure, on the
//   plane at unit distance) subtends dω = A cos³θ (θ off the face's axis),
//   so the weight 2π α_max sin α / (A cos³θ N) counts each texel exactly
//   once in expectation, on whichever faces the cap reaches.
// - A patch of an emissive surface (cube RSM, LIGHT_PATCH): its flux lies
//   in the hemisphere about its normal (both, two-sided), whatever the
//   receiver, and a receiver beside the emitter is lit by texels far from
//   its own direction: directions are uniform over the emitting
//   hemisphere, cos α = 1 − ξ1 about the normal (1 − 2ξ1: the sphere),
//   weight 2π / (A cos³θ N) (4π). The paper's weights do not apply.
//
// With several lights, light i's n_i samples estimate its RSM's sum: each
// weight above times N / n_i (its gather_scale).
//
// The paper's ξ1² weights are the consistent ones times 1.5 ξ1 (the same
// total over a uniform integrand): they over-weight the rim, a bias that
// more samples do not remove (kept as a mode). Interleaved, a sub-buffer
// gathers only the samples [first, first + count) (its subset), each
// `scale` times its weight in the full gather (SubsetPush).

// What one light's samples share at a receiver x: the light's constants
// (read once per run of its samples, not per sample: a dynamically indexed
// buffer load costs a gather per lane on a CPU driver) and x's frame.
struct GatherFrame {
    bool cube;
    // A patch: directions uniform over its emitting hemisphere (sphere) about `a`.
    bool emitter_patch;
    bool two_sided;
    float radius;
    float texel_measure;
    // N / n_i (1 for a frame of one light).
    float scale;
    uint first_layer;
    vec3 position;
    // Cube: the unit direction from the light to x, a basis about it, and
    // the distance the sample points are placed at.
    vec3 a, t, b;
    float reach;
    // One layer: x's projection, the map edges it lies on, their fold, its layer.
    vec2 c;
    bvec2 low, high;
    float fold;
    uint layer;
};

GatherFrame gather_frame(uint li, vec3 x) {
    GatherFrame g;
    g.cube = lights.light[li].layers > 1u;
    g.emitter_patch = light_type(li) == LIGHT_PATCH;
    g.two_sided = lights.light[li].cos_outer < -0.5;
    g.radius = lights.light[li].gather_radius;
    g.texel_measure = lights.light[li].texel_measure;
    g.scale = lights.light[li].gather_scale;
    g.first_layer = lights.light[li].first_layer;
    g.position = lights.light[li].position;
    if (g.cube) {
        vec3 to_x = x - g.position;
        float dist = length(to_x);
        g.a = dist > 0.0 ? to_x / dist : vec3(0.0, -1.0, 0.0);
        if (g.emitter_patch) g.a = lights.light[li].direction;
        tangent_basis(g.a, g.t, g.b);
        // Points at the receiver's distance keep the projection's precision
        // at any scene scale.
        g.reach = max(dist, 1e-30);
    } else {
        vec2 map = vec2(frame.light_map_size);
        g.c = rsm_project(li, x, g.layer);
        g.low = lessThanEqual(g.c, vec2(0.0));
        g.high = greaterThanEqual(g.c, map);
        g.fold = (g.low.x || g.high.x ? 0.5 : 1.0) * (g.low.y || g.high.y ? 0.5 : 1.0);
    }
    return g;
}

// One sample from offset o of the cube RSM of the light `g` was made for:
// its consistent (or paper) weight, before the 1/N, and its texel (weight 0:
// none); gather_cube_sample: that weight times E_p(x).
float gather_cube_weight(GatherFrame g, vec2 o, bool paper, out ivec3 sample_texel) {
    sample_texel = ivec3(0);
    float xi1 = length(o);
    if (!(xi1 > 0.0)) return 0.0;
    float radius = g.radius;
    ivec2 size = ivec2(frame.light_map_size);
    vec2 map = vec2(size);
    float alpha = min(xi1, 1.0) * radius;
    vec2 d = o / xi1;
    float cos_alpha = cos(alpha), sin_alpha = sin(alpha);
    if (g.emitter_patch) {
        cos_alpha = g.two_sided ? 1.0 - 2.0 * min(xi1, 1.0) : 1.0 - min(xi1, 1.0);
        sin_alpha = sqrt(max(0.0, 1.0 - cos_alpha * cos_alpha));
    }
    vec3 w = cos_alpha * g.a + sin_alpha * (d.x * g.t + d.y * g.b);
    uint layer = g.first_layer + cube_face(w);
    vec3 aw = abs(w);
    float cos_axis = max(aw.x, max(aw.y, aw.z)) / max(length(w), 1e-30);
    vec4 clip = map_layers.layer[layer].view_proj * vec4(g.position + w * g.reach, 1.0);
    ivec2 texel = clamp(ivec2(floor((clip.xy / clip.w * 0.5 + 0.5) * map)), ivec2(0), size - 1);
    float cube_solid_angle = g.texel_measure * cos_axis * cos_axis * cos_axis;
    float weight = 2.0 * PI * radius * sin_alpha / cube_solid_angle;
    if (paper) weight *= 1.5 * xi1;
    if (g.emitter_patch) weight = (g.two_sided ? 4.0 : 2.0) * PI / cube_solid_angle;
    sample_texel = ivec3(texel, layer);
    return weight;
}
vec3 gather_cube_sample(GatherFrame g, vec3 x, vec3 n, vec2 o, bool paper) {
    ivec3 texel;
    float weight = gather_cube_weight(g, o, paper, texel);
    return weight > 0.0 ? weight * vpl_irradiance(x, n, texel) : vec3(0.0);
}

// The same in the light's one layer.
float gather_layer_weight(GatherFrame g, vec2 o, bool paper, out ivec3 sample_texel) {
    sample_texel = ivec3(0);
    float xi1 = length(o);
    if (!(xi1 > 0.0)) return 0.0;
    ivec2 size = ivec2(frame.light_map_size);
    vec2 map = vec2(size);
    vec2 d = o / xi1;
    if (g.low.x) d.x = abs(d.x);
    if (g.high.x) d.x = -abs(d.x);
    if (g.low.y) d.y = abs(d.y);
    if (g.high.y) d.y = -abs(d.y);
    // Distance from c to the map's edge along d.
    vec2 c = g.c;
    vec2 edge = vec2(d.x > 0.0 ? (map.x - c.x) / d.x : d.x < 0.0 ? -c.x / d.x : 1e30,
                     d.y > 0.0 ? (map.y - c.y) / d.y : d.y < 0.0 ? -c.y / d.y : 1e30);
    float r = min(g.radius, min(edge.x, edge.y));
    xi1 = min(xi1, 1.0);
    ivec2 texel = clamp(ivec2(floor(c + d * (xi1 * r))), ivec2(0), size - 1);
    float weight = 2.0 * PI * r * r * xi1 * g.fold;
    if (paper) weight *= 1.5 * xi1;
    sample_texel = ivec3(texel, g.layer);
    return weight;
}
vec3 gather_layer_sample(GatherFrame g, vec3 x, vec3 n, vec2 o, bool paper) {
    ivec3 texel;
    float weight = gather_layer_weight(g, o, paper, texel);
    return weight > 0.0 ? weight * vpl_irradiance(x, n, texel) : vec3(0.0);
}

vec3 rsm_gather_subset(vec3 x, vec3 n, uint first, uint count, float scale) {
    bool paper = frame.gather_paper_weights != 0u;
    vec3 sum = vec3(0.0);
    uint done = 0u;
    // Each sub-buffer's samples are sorted by light (renderer/indirect.rs):
    // a light's frame is made once per run of its samples, and the choice
    // of its map's kind is made outside the loop over them: a CPU driver
    // runs both sides of a branch inside a loop, but leaves a loop at once
    // when no lane is in it. One light: one run, its scale 1 (the bits of a
    // gather of one light).
    uint end = first + count;
#if VPL_VISIBILITY == VISIBILITY_RAYS
    // With rays, in batches of VISIBILITY_BATCH samples: a run of one
    // light's samples is cut at a batch's end (its frame made again).
    for (uint i = first; i < end;) {
        uint batch_end = min(end, i + VISIBILITY_BATCH);
        while (i < batch_end) {
            uvec2 run = texelFetch(rsm_sample_lights, int(i), 0).rg;
            GatherFrame g = gather_frame(run.x, x);
            uint stop = clamp(run.y, i + 1u, batch_end);
            ivec3 texel;
            if (g.cube) {
                for (; i < stop; ++i) {
                    done += 1u;
                    float weight = gather_cube_weight(g, texelFetch(rsm_offsets, int(i), 0).xy, paper, texel);
                    if (weight > 0.0) vpl_defer(x, n, texel, g.scale * weight);
                }
            } else {
                for (; i < stop; ++i) {
                    done += 1u;
                    float weight = gather_layer_weight(g, texelFetch(rsm_offsets, int(i), 0).xy, paper, texel);
                    if (weight > 0.0) vpl_defer(x, n, texel, g.scale * weight);
                }
            }
        }
        sum += visibility_flush(x, n);
    }
#else
    for (uint i = first; i < end;) {
        uvec2 run = texelFetch(rsm_sample_lights, int(i), 0).rg;
        GatherFrame g = gather_frame(run.x, x);
        uint stop = clamp(run.y, i + 1u, end);
        if (g.cube) {
            for (; i < stop; ++i) {
                done += 1u;
                sum += g.scale * gather_cube_sample(g, x, n, texelFetch(rsm_offsets, int(i), 0).xy, paper);
            }
        } else {
            for (; i < stop; ++i) {
                done += 1u;
                sum += g.scale * gather_layer_sample(g, x, n, texelFetch(rsm_offsets, int(i), 0).xy, paper);
            }
        }
    }
#endif
    vpl_loop_ran(done, count);
    return sum * (scale * frame.rsm_flux_unit / float(max(frame.vpl_count, 1u)));
}

// The gather of every sample.
vec3 rsm_gather(vec3 x, vec3 n) {
    return rsm_gather_subset(x, n, 0u, frame.vpl_count, 1.0);
}
#endif

#endif

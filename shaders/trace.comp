#version 460
// `trace`: the ground truth. Per G-buffer pixel x (normal n), one-bounce
// diffuse indirect irradiance with visibility,
//   E(x) = ∫ L(y→x) cosθ_x dω,  L(y→x) = (ρ(y)/π) E_d(y),
// with E_d(y) = Σ_i E_i(y) the lights' irradiance at the surface y seen
// along ω, by SPEC §3 (lighting.glsl: the same spot falloff and distance
// clamp as the rasterised direct light), each times a shadow ray's
// visibility. Each sample takes two directions, combined per light by
// multiple importance sampling (balance heuristic), which is unbiased
// whatever the scene:
//   a) cosine-weighted about n (pdf cosθ_x/π): good where the lit surfaces
//      are large or far; at the surface y it meets, a shadow ray to every
//      light (frame.trace_every_light), or to one light chosen by power;
//   b) from a light chosen by power (probability P_i): a ray leaving it by
//      its emission (a uniform direction of a point light, a spot's in
//      proportion to its falloff, a uniform point of the rectangle a sun's
//      light crosses) hits y, connected to x by a visibility ray: good
//      where the lit surfaces are small (a spot's patch).
// Light i's term of a sample is g_i(ω)/(p_a + P_i p_b,i) by either
// strategy, pdfs in solid angle at x (p_b,i: light i's own); where
// strategy a chooses one light too, both divide by P_i once more.
// Emissive surfaces (push.emitters triangles; their patch lights, which
// stand for them in the other techniques, are skipped here): at y, the
// irradiance they give is estimated by next-event estimation (a point of a
// triangle chosen by flux, alias table) and a cosine-weighted ray from y
// that meets an emitter, combined by the balance heuristic; the direct
// light at x alike, its cosine ray strategy a's. Each dispatch adds
// `samples` per pixel for a band of rows to running sums and writes the
// mean and its standard error; the first of a run also writes the direct
// light at x with a shadow ray (with emitters, every dispatch: their part
// is a running mean too, in trace_direct_sum).
#include "frame.glsl"
#include "lighting.glsl"
#include "bvh.glsl"
#include "ray_offset.glsl"
#include "random.glsl"
#include "basis.glsl"
#include "loop_limit.glsl"

#define RAY_KINDS 5

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 0) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
// rgb: Σ values, w: samples; w: the largest channel of any sample (the
// standard error comes from trace_group_sum).
layout(set = 1, binding = 8, rgba32f) uniform image2D trace_sum;
layout(set = 1, binding = 9, rgba32f) uniform image2D trace_peak;
layout(set = 1, binding = 10, rgba32f) uniform writeonly image2D direct_irradiance;
layout(set = 1, binding = 11, rgba32f) uniform writeonly image2D indirect_irradiance;
layout(set = 1, binding = 12, rgba32f) uniform writeonly image2D indirect_stderr;
// The rays cast, by kind (RAY_*), as 64-bit counts: (low, high) words;
// then, at RAY_KINDS, the ray origins that were not finite (ray_offset.glsl),
// and at RAY_KINDS + 1 the invocations whose loops lavapipe cut short
// (loop_limit.glsl).
layout(set = 1, binding = 13, std430) buffer RayCounts { uint ray_counts[2 * (RAY_KINDS + 2)]; };
// rgb: Σ the emitters' direct light over samples, w: samples (with emitters).
layout(set = 1, binding = 14, rgba32f) uniform image2D trace_direct_sum;
// An emissive triangle: its alias-table entry (kept below `threshold`,
// else `alias`), BVH slot and the density per m² of the points it gives.
struct TraceEmitter {
    float threshold;
    uint alias;
    uint slot;
    float area_pdf;
};
layout(set = 1, binding = 15, std430) readonly buffer Emitters { TraceEmitter trace_emitters[]; };
// rgb: Σ of the samples of group g (halton2's), in layer g.
layout(set = 1, binding = 16, rgba32f) uniform image2DArray trace_group_sum;
layout(push_constant) uniform TracePush {
    // Samples already in the sums (0: the first dispatch, which starts them).
    uint sample_base;
    uint samples;
    uint row_begin;
    uint row_end;
    uint seed;
    // Emissive triangles in trace_emitters (0: none).
    uint emitters;
    uint _pad1;
    uint _pad2;
} push;

// Two uniform numbers in [0, 1) for sample k of pixel p, stream `stream`.
vec2 random2(uvec2 p, uint k, uint stream) {
    return key_random2(sample_key(p, frame.output_size.x, k, push.seed), stream);
}

// Rays this invocation cast, by kind: counted where each is cast, summed
// over the group in shared memory and added to ray_counts once per group.
const uint RAY_BOUNCE = 0u;     // strategy a: a cosine-weighted ray from x
const uint RAY_LIGHT = 1u;      // strategy b: a ray leaving the light
const uint RAY_SHADOW = 2u;     // from a surface y a bounce ray found, to a light
const uint RAY_CONNECTION = 3u; // from a surface y a light ray found, to x
const uint RAY_DIRECT = 4u;     // from x to each light, once (direct.exr)
uint cast_rays[RAY_KINDS];
shared uint group_rays[RAY_KINDS];

// A cosine-weighted direction about the unit normal n.
vec3 cosine_direction(vec3 n, vec2 xi) {
    vec3 t, bt;
    tangent_basis(n, t, bt);
    float r = sqrt(xi.x);
    float phi = 2.0 * PI * xi.y;
    return normalize(r * cos(phi) * t + r * sin(phi) * bt + sqrt(max(0.0, 1.0 - xi.x)) * n);
}

// The light chosen by power for a uniform u (the first whose cumulative
// probability exceeds it), by bisection of the lights' select_cdf.
uint choose_light(float u) {
    uint lo = 0u, hi = frame.light_count - 1u;
    while (lo < hi) {
        uint mid = (lo + hi) >> 1;
        if (u < lights.light[mid].select_cdf) hi = mid;
        else lo = mid + 1u;
    }
    return lo;
}

// Light li's irradiance at p (unit normal n, the side the light must be
// on), with a shadow ray from p offset along n, counted as `kind`.
vec3 traced_direct(uint li, vec3 p, vec3 n, uint kind) {
    vec3 l;
    vec3 e = light_irradiance(li, p, n, l);
    if (all(equal(e, vec3(0.0)))) return e;
    cast_rays[kind] += 1u;
    vec3 origin = offset_point(p, n);
    // To the light itself, as rays from the light start at it: geometry at
    // any distance short of the light blocks both.
    float t_max = 3.4e38;
    if (light_type(li) != LIGHT_DIRECTIONAL) t_max = length(lights.light[li].position - origin);
    BvhHit h;
    return bvh_intersect(origin, l, t_max, true, h) ? vec3(0.0) : e;
}

// A surface point a ray met: position, geometric normal facing the ray's
// origin, shading normal on the same side, albedo.
struct Surface {
    vec3 p;
    vec3 geometric;
    vec3 n;
    vec3 albedo;
};

Surface surface_at(vec3 origin, vec3 dir, BvhHit h) {
    uint s = h.slot;
    vec3 v0 = tri_position(3u * s).xyz;
    vec3 geometric = normalize(cross(tri_position(3u * s + 1u).xyz - v0, tri_position(3u * s + 2u).xyz - v0));
    if (dot(geometric, dir) > 0.0) geometric = -geometric;
    vec4 a = tri_shading[4u * s], b = tri_shading[4u * s + 1u], c = tri_shading[4u * s + 2u];
    float w = 1.0 - h.u - h.v;
    // The hit rebuilt from its barycentrics: its rounding is that of the
    // triangle's coordinates, not of origin + t·dir (the ray's length).
    // From its first vertex along the edges: the edges are short, so the
    // sum rounds once at the coordinates' magnitude (w·v0 + u·v1 + v·v2
    // rounds three products and two sums there).
    vec3 p = v0 + h.u * (tri_position(3u * s + 1u).xyz - v0) + h.v * (tri_position(3u * s + 2u).xyz - v0);
    vec3 n = w * a.xyz + h.u * b.xyz + h.v * c.xyz;
    float len = length(n);
    n = len > 1e-12 ? n / len : geometric;
    if (dot(n, geometric) < 0.0) n = -n;
    return Surface(p, geometric, n, trace_albedo(s, h.u, h.v));
}

// Whether the trace lights by light li: every light but an emitter's
// patches (the emitter's triangles light instead).
bool traced_light(uint li) {
    return light_type(li) != LIGHT_PATCH;
}

// Irradiance at p (unit shading normal n, geometric normal g on the same
// side) from the emitters, one sample of each half of their balance-
// heuristic pair, each E = L·cosθ_p / (p_light + p_bsdf) in solid angle at
// p: a point z of a triangle chosen by flux (xi), connected by a shadow ray
// counted as `shadow_kind`; and, where `bsdf` (a cosine ray from p) met an
// emitter at `hit`, its radiance. Squared distances are clamped at the
// direct light's (frame.direct_min_distance), as the punctual lights'.
vec3 emitted_irradiance(vec3 p, vec3 n, vec3 g, vec3 xi, uint shadow_kind, vec3 bsdf, bool bsdf_hit, BvhHit hit) {
    vec3 e = vec3(0.0);
    float min_d2 = frame.direct_min_distance * frame.direct_min_distance;
    // The triangle: slot ⌊xi.x·n⌋ of the alias table, or its alias.
    float x = xi.x * float(push.emitters);
    uint i = min(uint(x), push.emitters - 1u);
    TraceEmitter em = trace_emitters[i];
    if (x - float(i) >= em.threshold) em = trace_emitters[em.alias];
    uint s = em.slot;
    // A uniform point of it (u = √a(1 − b), v = √a·b).
    float r = sqrt(xi.y);
    float u = r * (1.0 - xi.z), v = r * xi.z;
    vec3 v0 = tri_position(3u * s).xyz;
    vec3 e1 = tri_position(3u * s + 1u).xyz - v0, e2 = tri_position(3u * s + 2u).xyz - v0;
    vec3 z = v0 + u * e1 + v * e2;
    vec3 zn = normalize(cross(e1, e2));
    vec3 to_z = z - p;
    float d2 = dot(to_z, to_z);
    vec3 w = to_z * inversesqrt(max(d2, 1e-30));
    float cos_p = dot(n, w), cos_z = abs(dot(zn, w));
    if (cos_p > 0.0 && dot(g, w) > 0.0 && cos_z > 0.0) {
        vec3 radiance = trace_emission(s, u, v, -w);
        if (any(greaterThan(radiance, vec3(0.0)))) {
            float p_light = em.area_pdf * max(d2, min_d2) / cos_z;
            vec3 origin = offset_point(p, g);
            // To just short of z, off its surface on p's side.
            vec3 target = offset_point(z, dot(zn, w) < 0.0 ? zn : -zn);
            vec3 span = target - origin;
            float reach = length(span);
            cast_rays[shadow_kind] += 1u;
            BvhHit blocker;
            if (reach > 0.0 && !bvh_intersect(origin, span / reach, reach, true, blocker))
                e += radiance * cos_p / (p_light + cos_p / PI);
        }
    }
    if (bsdf_hit) {
        float pdf = trace_emission_pdf(hit.slot);
        if (pdf > 0.0) {
            vec3 radiance = trace_emission(hit.slot, hit.u, hit.v, -bsdf);
            vec3 h0 = tri_position(3u * hit.slot).xyz;
            vec3 hn = normalize(cross(tri_position(3u * hit.slot + 1u).xyz - h0, tri_position(3u * hit.slot + 2u).xyz - h0));
            float cos_h = abs(dot(hn, bsdf));
            float cos_b = max(dot(n, bsdf), 0.0);
            if (cos_h > 0.0 && cos_b > 0.0)
                e += radiance * cos_b / (pdf * max(hit.t * hit.t, min_d2) / cos_h + cos_b / PI);
        }
    }
    return e;
}

// The radical inverse of k in `base` (Halton's sequence).
float radical_inverse(uint k, uint base) {
    float inv = 1.0 / float(base), f = inv, r = 0.0;
    while (k > 0u) {
        uint q = k / base;
        r += f * float(k - q * base);
        k = q;
        f *= inv;
    }
    return r;
}

// The samples of a pixel fall in TRACE_GROUPS independent groups: sample k
// in group k mod TRACE_GROUPS, as the (k / TRACE_GROUPS)th point of
// Halton's sequence, rotated by the group's own uniform shift
// (Cranley-Patterson; stream `stream` of the key of the pixel's sample
// g). Each sample is still uniform, so the mean stays unbiased, while a
// group's points fill the square far more evenly than random ones; the
// groups are independent, so the spread of their means is the mean's
// standard error (trace_pixel), where the samples' own variance would
// overstate it (3-4 times on the Cornell box). The cosine direction at x,
// the ray from the light and the emitter point x's direct light chooses
// use it. Four groups: eight spread the points too thin (measured on the
// Cornell box at 256 spp: 4.1 times the variance of four; one group,
// 1.8-2.3 times less, but no error estimate); the standard error of one
// pixel then has three degrees of freedom.
#define TRACE_GROUPS 4u
vec2 halton2(uvec2 p, uint k, uint stream, uint b0, uint b1) {
    uint group = k % TRACE_GROUPS, index = k / TRACE_GROUPS;
    vec2 shift = key_random2(sample_key(p, frame.output_size.x, group, push.seed), stream);
    return fract(vec2(radical_inverse(index, b0), radical_inverse(index, b1)) + shift);
}

// Three uniform numbers in [0, 1) for sample k of pixel p, streams `a` and `a + 1`.
vec3 random3(uvec2 p, uint k, uint a) {
    return vec3(random2(p, k, a), random2(p, k, a + 1u).x);
}

// Light li's irradiance at y on its side facing `toward` (its shading
// normal), when the light is on that side and sees y; 0 otherwise. `lit`:
// whether the light sees that side at all (for the pdf of strategy b).
vec3 lit_irradiance(uint li, Surface y, out bool lit) {
    lit = false;
    vec3 e = traced_direct(li, y.p, y.geometric, RAY_SHADOW);
    if (all(equal(e, vec3(0.0)))) return e;
    lit = true;
    vec3 l;
    return light_irradiance(li, y.p, y.n, l);
}

// A spot's falloff (lighting.glsl's light_falloff: 1 inside the inner
// cone, ((cosθ − cos_outer) / D)² in the ring, D = max(0.001, cos_inner −
// cos_outer)) integrated over directions, ∫ falloff dω = 2π (cap + ring):
// the cap where it is 1 and the ring's (1/3 of its cosine range).
// src/lights.rs's `power` integrates the same.
float spot_cap_measure(uint li) {
    float cos_outer = lights.light[li].cos_outer;
    float d = max(0.001, lights.light[li].cos_inner - cos_outer);
    return max(0.0, 1.0 - (cos_outer + d));
}
float spot_ring_measure(uint li) {
    float cos_outer = lights.light[li].cos_outer;
    float d = max(0.001, lights.light[li].cos_inner - cos_outer);
    // The ring runs from cos_outer to min(1, cos_outer + d).
    float top = min(1.0, cos_outer + d) - cos_outer;
    return top * top * top / (3.0 * d * d);
}

// Strategy b's density of a lit surface point y, per unit area, given
// light li: its pdf of the direction (or sun point) that reaches y, times
// the cosine at y over the squared distance (1 for a sun).
float light_area_pdf(uint li, Surface y) {
    if (light_type(li) == LIGHT_DIRECTIONAL) {
        float area = length(cross(lights.light[li].sun_edge_u.xyz, lights.light[li].sun_edge_v.xyz));
        return abs(dot(y.geometric, lights.light[li].direction)) / area;
    }
    vec3 d = y.p - lights.light[li].position;
    float d2 = dot(d, d);
    vec3 w = d * inversesqrt(d2);
    float direction_pdf = 1.0 / (4.0 * PI);
    if (light_type(li) == LIGHT_SPOT) {
        // Directions in proportion to the spot's falloff.
        float falloff = light_falloff(li, -w);
        if (falloff <= 0.0) return 0.0;
        direction_pdf = falloff / (2.0 * PI * (spot_cap_measure(li) + spot_ring_measure(li)));
    }
    return direction_pdf * abs(dot(y.geometric, w)) / d2;
}

// A ray leaving light li by strategy b: origin and unit direction.
void sample_light_ray(uint li, vec2 xi, out vec3 origin, out vec3 dir) {
    vec3 direction = lights.light[li].direction;
    if (light_type(li) == LIGHT_DIRECTIONAL) {
        origin = lights.light[li].sun_origin.xyz + xi.x * lights.light[li].sun_edge_u.xyz + xi.y * lights.light[li].sun_edge_v.xyz;
        dir = direction;
        return;
    }
    origin = lights.light[li].position;
    // Uniform over the sphere (point); a spot's in proportion to its
    // falloff: the cap (uniform in cosθ) or the ring, whose density in cosθ
    // grows as (cosθ − cos_outer)², chosen by their measures.
    float z = 1.0 - 2.0 * xi.x;
    if (light_type(li) == LIGHT_SPOT) {
        float cos_outer = lights.light[li].cos_outer;
        float cap = spot_cap_measure(li), ring = spot_ring_measure(li);
        float d = max(0.001, lights.light[li].cos_inner - cos_outer);
        float u = xi.x * (cap + ring);
        if (u < ring) {
            float top = min(1.0, cos_outer + d) - cos_outer;
            z = cos_outer + top * pow(u / ring, 1.0 / 3.0);
        } else {
            z = 1.0 - (u - ring);
        }
        z = min(z, 1.0);
    }
    float r = sqrt(max(0.0, 1.0 - z * z));
    float phi = 2.0 * PI * xi.y;
    vec3 axis = light_type(li) == LIGHT_SPOT ? direction : vec3(0.0, 0.0, 1.0);
    vec3 t, bt;
    tangent_basis(axis, t, bt);
    dir = normalize(r * cos(phi) * t + r * sin(phi) * bt + z * axis);
}

// Solid-angle densities at x (normal n) of the two strategies for the
// direction w to the surface y at distance dist that light li lights:
// p_a + P_i p_b,i where strategy a traces every light (P_i: the
// probability strategy b chose li), p_a + p_b,i where both chose li (the
// caller divides by P_i).
float pdf_sum(uint li, vec3 n, vec3 w, float dist, Surface y, bool lit) {
    float pa = max(dot(n, w), 0.0) / PI;
    float cos_y = abs(dot(y.geometric, w));
    float pb = lit && cos_y > 0.0 ? light_area_pdf(li, y) * dist * dist / cos_y : 0.0;
    return pa + (frame.trace_every_light != 0u ? lights.light[li].select_probability : 1.0) * pb;
}

// Strategy a's term of light li at the surface y a bounce ray met.
vec3 bounce_term(uint li, vec3 x, vec3 n, vec3 w, Surface y) {
    bool lit;
    vec3 e = lit_irradiance(li, y, lit);
    // Distances from x, as strategy b measures them.
    return lit ? y.albedo / PI * e * max(dot(n, w), 0.0) / pdf_sum(li, n, w, distance(x, y.p), y, lit) : vec3(0.0);
}

// One MIS sample of E(x) at x (normal n, `origin` offset off it); adds
// one sample of the emitters' direct light at x to `emitted`.
vec3 sample_indirect(vec3 x, vec3 n, vec3 origin, uvec2 pixel, uint k, inout vec3 emitted) {
    vec3 value = vec3(0.0);
    // Which light strategy b leaves (and, beyond trace_every_light's
    // count, the one strategy a's surface is lit by): by power.
    bool several = frame.light_count > 1u;
    vec2 choice = several ? random2(pixel, k, 2u) : vec2(0.0);
    // a) A cosine-weighted direction.
    vec3 w = cosine_direction(n, halton2(pixel, k, 8u, 2u, 3u));
    BvhHit h;
    cast_rays[RAY_BOUNCE] += 1u;
    bool hit = bvh_intersect(origin, w, 3.4e38, false, h);
    if (push.emitters > 0u) {
        // The emitters' direct light at x: its cosine ray is this one.
        vec3 xi = vec3(random2(pixel, k, 3u).x, halton2(pixel, k, 9u, 5u, 7u));
        emitted += emitted_irradiance(x, n, n, xi, RAY_DIRECT, w, hit, h);
    }
    if (hit) {
        Surface y = surface_at(origin, w, h);
        if (frame.trace_every_light != 0u) {
            for (uint li = 0u; li < frame.light_count; ++li)
                if (traced_light(li)) value += bounce_term(li, x, n, w, y);
        } else {
            uint li = choose_light(choice.y);
            float chosen = lights.light[li].select_probability;
            if (chosen > 0.0) value += bounce_term(li, x, n, w, y) / chosen;
        }
        if (push.emitters > 0u) {
            // The light y reflects from the emitters: ρ(y)/π · E_e(y) · cosθ_x
            // over strategy a's pdf cosθ_x/π (strategy b leaves punctual
            // lights only).
            vec3 yd = cosine_direction(y.n, random2(pixel, k, 5u));
            BvhHit yh;
            bool y_hit = false;
            if (dot(yd, y.geometric) > 0.0) {
                cast_rays[RAY_BOUNCE] += 1u;
                y_hit = bvh_intersect(offset_point(y.p, y.geometric), yd, 3.4e38, false, yh);
            }
            value += y.albedo * emitted_irradiance(y.p, y.n, y.geometric, random3(pixel, k, 6u), RAY_SHADOW, yd, y_hit, yh);
        }
    }
    // b) A ray from a light, connected to x: none where no punctual light emits.
    uint li = several ? choose_light(choice.x) : 0u;
    if (lights.light[li].select_probability <= 0.0) return value;
    // Where strategy a chose one light too, both divide by its probability.
    float chosen = frame.trace_every_light != 0u ? 1.0 : lights.light[li].select_probability;
    vec3 lo, ld;
    sample_light_ray(li, halton2(pixel, k, 10u, 11u, 13u), lo, ld);
    cast_rays[RAY_LIGHT] += 1u;
    if (bvh_intersect(lo, ld, 3.4e38, false, h)) {
        Surface y = surface_at(lo, ld, h);
        vec3 to_x = x - y.p;
        float dist = length(to_x);
        vec3 w_x = -to_x / max(dist, 1e-30);
        // y's side facing x must be the lit one, and x must face y.
        if (dot(y.geometric, to_x) > 0.0 && dot(n, w_x) > 0.0) {
            vec3 l;
            vec3 e = light_irradiance(li, y.p, y.n, l);
            vec3 from = offset_point(y.p, y.geometric);
            float reach = length(origin - from);
            BvhHit blocker;
            if (any(greaterThan(e, vec3(0.0)))) {
                cast_rays[RAY_CONNECTION] += 1u;
                if (!bvh_intersect(from, (origin - from) / reach, reach, true, blocker)) {
                    value += y.albedo / PI * e * dot(n, w_x) / (chosen * pdf_sum(li, n, w_x, dist, y, true));
                }
            }
        }
    }
    return value;
}

// Adds `n` to the 64-bit count of `kind` (its low word's carry goes to the
// high word: each add sees the value it added to).
void add_count(uint kind, uint n) {
    uint before = atomicAdd(ray_counts[2u * kind], n);
    if (before > 0xFFFFFFFFu - n) atomicAdd(ray_counts[2u * kind + 1u], 1u);
}

void trace_pixel(ivec2 p) {
    vec4 normal = texelFetch(gbuffer_normal, p, 0);
    vec3 sum = vec3(0.0);
    vec3 direct = vec3(0.0), emitted = vec3(0.0);
    // The largest channel of any one sample: a pixel whose samples are all
    // zero is given the standard error one such sample would have made.
    float peak = 0.0;
    vec3 group_value[TRACE_GROUPS];
    for (uint g = 0u; g < TRACE_GROUPS; ++g) group_value[g] = vec3(0.0);
    if (normal.w != 0.0) {
        vec3 x = texelFetch(gbuffer_position, p, 0).xyz;
        vec3 n = normalize(normal.xyz);
        vec3 origin = offset_point(x, n);
        for (uint i = 0u; i < push.samples; ++i) {
            vec3 value = sample_indirect(x, n, origin, uvec2(p), push.sample_base + i, emitted);
            sum += value;
            peak = max(peak, max(value.r, max(value.g, value.b)));
            group_value[(push.sample_base + i) % TRACE_GROUPS] += value;
        }
        // Every light, once (with emitters, once a dispatch: the same
        // bits each time); not one behind the side seen: the shadow ray
        // would meet the surface itself (or slip past its edge within the
        // ray offset).
        if (push.sample_base == 0u || push.emitters > 0u) {
            for (uint li = 0u; li < frame.light_count; ++li)
                if (traced_light(li) && !light_behind(normal.w, li)) direct += traced_direct(li, x, n, RAY_DIRECT);
        }
    }
    if (push.emitters > 0u) {
        vec4 emitted_total = vec4(emitted, float(push.samples));
        if (push.sample_base != 0u) emitted_total += imageLoad(trace_direct_sum, p);
        imageStore(trace_direct_sum, p, emitted_total);
        imageStore(direct_irradiance, p, vec4(direct + emitted_total.rgb / max(emitted_total.w, 1.0), 1.0));
    }
    vec4 total = vec4(sum, float(push.samples));
    if (push.sample_base != 0u) {
        total += imageLoad(trace_sum, p);
        peak = max(peak, imageLoad(trace_peak, p).w);
    } else if (push.emitters == 0u) {
        imageStore(direct_irradiance, p, vec4(direct, 1.0));
    }
    imageStore(trace_sum, p, total);
    imageStore(trace_peak, p, vec4(0.0, 0.0, 0.0, peak));
    float n_samples = total.w;
    vec3 mean = total.rgb / n_samples;
    // The mean's standard error from the spread of the groups' means (each
    // an independent estimate: Σ (mean_g − mean)² / (G (G − 1)) over the G
    // groups that hold samples; their counts differ by one at most, where
    // --spp is not a multiple of TRACE_GROUPS). Two samples or more (--spp
    // holds at least 2) fill two groups or more; one would state 0.
    uint n_total = push.sample_base + push.samples;
    vec3 spread = vec3(0.0);
    uint groups = 0u;
    for (uint g = 0u; g < TRACE_GROUPS; ++g) {
        vec3 group_sum = group_value[g];
        if (push.sample_base != 0u) group_sum += imageLoad(trace_group_sum, ivec3(p, g)).rgb;
        imageStore(trace_group_sum, ivec3(p, g), vec4(group_sum, 0.0));
        uint in_group = (n_total + TRACE_GROUPS - 1u - g) / TRACE_GROUPS;
        if (in_group == 0u) continue;
        vec3 d = group_sum / float(in_group) - mean;
        spread += d * d;
        groups += 1u;
    }
    vec3 mean_variance = groups >= 2u ? spread / float(groups * (groups - 1u)) : vec3(0.0);
    imageStore(indirect_irradiance, p, vec4(mean, 1.0));
    imageStore(indirect_stderr, p, vec4(sqrt(mean_variance), 1.0));
}

void main() {
    for (uint k = 0u; k < RAY_KINDS; ++k) cast_rays[k] = 0u;
    if (gl_LocalInvocationIndex < RAY_KINDS) group_rays[gl_LocalInvocationIndex] = 0u;
    barrier();
    ivec2 p = ivec2(gl_GlobalInvocationID.xy) + ivec2(0, int(push.row_begin));
    if (p.x < int(frame.output_size.x) && p.y < int(push.row_end)) trace_pixel(p);
    for (uint k = 0u; k < RAY_KINDS; ++k) {
        if (cast_rays[k] != 0u) atomicAdd(group_rays[k], cast_rays[k]);
    }
    // Rare (the tests fail on any): one add per invocation that had one.
    if (ray_non_finite_origins != 0u) add_count(RAY_KINDS, ray_non_finite_origins);
    if (loop_limit_spent(push.samples >> 31)) add_count(RAY_KINDS + 1u, 1u);
    barrier();
    if (gl_LocalInvocationIndex < RAY_KINDS && group_rays[gl_LocalInvocationIndex] != 0u) {
        add_count(gl_LocalInvocationIndex, group_rays[gl_LocalInvocationIndex]);
    }
}

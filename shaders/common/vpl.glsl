// Virtual point lights of the RSM and the estimators of the indirect
// irradiance they cause (SPEC §3, §4). The including shader binds the
// G-buffer and the RSM at set 1, bindings 0–4 (and the disc offsets at 5
// when it defines USE_RSM_OFFSETS).
#ifndef VPL_GLSL
#define VPL_GLSL
#include "frame.glsl"
#include "lighting.glsl"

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

// The G-buffer pixel a lighting pass's pixel q reads: q itself in the
// split G-buffer (bound at 0–1 when interleaving; it holds the G-buffer as
// the lighting reads it, at indirect resolution), else the output pixel
// under the indirect pixel's centre.
ivec2 receiver_pixel(ivec2 q) {
    return frame.interleave.z != 0u ? q : indirect_source_pixel(q);
}

// E_p(x)/Φ_p = cosθ_p cosθ_x / (π d² + k·A_p), with d² no smaller than
// frame.rsm.w, for a VPL at xp (normal np, patch area A_p). It spreads the VPL over a Lambertian disc of area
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
    float denominator = PI * max(d2, frame.rsm.w) + frame.rsm.z * area;
    return cos_p * cos_x / max(denominator, 1e-37);
}

// E_p(x) of the VPL of RSM texel `texel`, in units of Φ_unit.
vec3 vpl_irradiance(vec3 x, vec3 n, ivec3 texel) {
    vec3 flux = texelFetch(rsm_flux, texel, 0).rgb;
    if (max(flux.r, max(flux.g, flux.b)) <= 0.0) return vec3(0.0);
    vec4 position = texelFetch(rsm_position, texel, 0);
    vec3 np = texelFetch(rsm_normal, texel, 0).xyz;
    return flux * vpl_kernel(x, n, position.xyz, position.w, np);
}

// The RSM layer and the continuous texel coordinates x projects to,
// clamped to the map: a receiver outside the light's frustum gathers around
// the nearest edge (so that a disc of the map's diagonal still covers it all).
vec2 rsm_project(vec3 x, out uint layer) {
    layer = light_type() == LIGHT_DIRECTIONAL ? 0u : shadow_layer(x - frame.light_position.xyz);
    vec4 clip = frame.light_view_proj[layer] * vec4(x, 1.0);
    vec2 size = vec2(frame.indirect_sizes.zw);
    // Behind a spot light there is no projection: the disc is centred.
    if (clip.w <= 0.0) return 0.5 * size;
    return clamp((clip.xy / clip.w * 0.5 + 0.5) * size, vec2(0.0), size);
}

// Sum of E_p(x) over the RSM rows [row_begin, row_end) of `layer`, in W units.
vec3 rsm_sum_rows(vec3 x, vec3 n, uint layer, uint row_begin, uint row_end) {
    vec3 sum = vec3(0.0);
    int width = int(frame.indirect_sizes.z);
    for (int t = int(row_begin); t < int(row_end); ++t)
        for (int s = 0; s < width; ++s)
            sum += vpl_irradiance(x, n, ivec3(s, t, layer));
    return sum * frame.rsm.y;
}

// The exhaustive sum: every RSM texel of every layer is a VPL.
vec3 rsm_exhaustive(vec3 x, vec3 n) {
    vec3 sum = vec3(0.0);
    for (uint layer = 0u; layer < uint(frame.shadow.w + 0.5); ++layer)
        sum += rsm_sum_rows(x, n, layer, 0u, frame.indirect_sizes.w);
    return sum;
}

#ifdef USE_RSM_OFFSETS
// RSM gather (Dachsbacher & Stamminger 2005): N texels of a disc of radius
// r_max texels around x's projection. A stored offset o has density
// 1/(2π r_max² |o|) per texel, so the consistent weight of a sample is
// 2π r_max² |o| / N and the sum estimates, without bias, every texel inside
// the disc (SPEC §4). The paper's ξ1² weights, normalised to the same total
// (3π r_max² ξ1² / N), over-weight the rim: kept as a mode. Interleaved,
// a sub-buffer gathers only the samples [first, first + count) (its subset),
// each `scale` times its weight in the full gather (SubsetPush).
vec3 rsm_gather_subset(vec3 x, vec3 n, uint first, uint count, float scale) {
    uint layer;
    vec2 centre = rsm_project(x, layer);
    float radius = frame.gather.y;
    bool paper = frame.gather.z > 0.5;
    ivec2 size = ivec2(frame.indirect_sizes.zw);
    vec3 sum = vec3(0.0);
    for (uint i = first; i < first + count; ++i) {
        vec2 o = texelFetch(rsm_offsets, int(i), 0).xy;
        ivec2 t = ivec2(floor(centre + radius * o));
        if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, size))) continue;
        float r = length(o);
        float weight = paper ? 3.0 * r * r : 2.0 * r;
        sum += weight * vpl_irradiance(x, n, ivec3(t, layer));
    }
    return sum * (PI * radius * radius / float(max(uint(frame.gather.x), 1u)) * scale * frame.rsm.y);
}

// The gather of every sample.
vec3 rsm_gather(vec3 x, vec3 n) {
    return rsm_gather_subset(x, n, 0u, uint(frame.gather.x), 1.0);
}
#endif

#endif

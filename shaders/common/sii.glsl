// Splatting indirect illumination (SPEC §4): the N VPLs `vpl_select` chose,
// as the splat shaders and the SII upsample read them. Set 1 binds the
// G-buffer and the RSM at 0–4 (vpl.glsl), the VPLs' atlas positions at 5
// and their weights at 9.
#ifndef SII_GLSL
#define SII_GLSL
#include "vpl.glsl"

// Per VPL, the centre of its RSM texel in the RSM atlas: u across the map's
// width, v down its layers stacked one under the other (height × layers).
layout(set = 1, binding = 5) uniform sampler1D vpl_positions;
layout(set = 1, binding = 9, std430) readonly buffer VplWeights {
    // S: the sum over the RSM of each texel's largest flux channel, in Φ_unit.
    float total_flux;
    // w_i: the estimate is Σ_i w_i E_{p_i}(x) (vpl_select.comp).
    float weight[];
} vpl_weights;

struct Vpl {
    // Its index among the N (its imperfect shadow map's tile).
    uint index;
    vec3 position;
    // The area of the kernel's disc (k times it): the area the VPL stands
    // for, max(w_i, 1)·A_p (A_p its texel's patch area), so that a VPL
    // carrying w_i texels' flux stays bounded near the receiver as its texel
    // is; or A_p alone (frame.vpl_texel_disc = 1), unbiased. With every texel
    // selected w_i = 1 and both are the exhaustive kernel.
    float area;
    vec3 normal;
    // w_i Φ_p in W.
    vec3 flux;
    // R²: the splat bounds the lobe d ≤ R √cosθ_p where the point kernel
    // bound w_i max(Φ_p) cosθ_p / (π d²) reaches the cut irradiance τ.
    float radius2;
};

// The RSM texel (s, t, layer) of atlas coordinates uv.
ivec3 vpl_atlas_texel(vec2 uv) {
    ivec2 size = ivec2(frame.light_map_size);
    int layers = int(frame.light_layers);
    int s = clamp(int(uv.x * float(size.x)), 0, size.x - 1);
    int row = clamp(int(uv.y * float(size.y * layers)), 0, size.y * layers - 1);
    return ivec3(s, row % size.y, row / size.y);
}

// Whether splats are bounded (a threshold t > 0).
bool sii_bounded() {
    return frame.splat_threshold > 0.0;
}

// VPL i, read from the RSM. τ = t · S Φ_unit / (N · A_scene): t times one
// VPL's share of the bounce's mean exitance over the scene's surface. Then R² = w_i max(Φ_p) / (π τ) = w_i max(Φ_p) N A_scene / (π t S).
Vpl sii_vpl(int i) {
    ivec3 texel = vpl_atlas_texel(texelFetch(vpl_positions, i, 0).xy);
    float w = vpl_weights.weight[i];
    vec4 position = texelFetch(rsm_position, texel, 0);
    vec3 flux = texelFetch(rsm_flux, texel, 0).rgb * w;
    Vpl v;
    v.index = uint(i);
    v.position = position.xyz;
    // max(w, 1): a texel chosen about 1/w times (w < 1) is spread over its
    // own patch, not less, so that the copies add up to its exhaustive term.
    v.area = frame.vpl_texel_disc != 0u ? position.w : position.w * max(w, 1.0);
    v.normal = texelFetch(rsm_normal, texel, 0).xyz;
    v.flux = flux * frame.rsm_flux_unit;
    float peak = max(flux.r, max(flux.g, flux.b));
    float total = vpl_weights.total_flux;
    v.radius2 = sii_bounded() && total > 0.0
        ? peak * (float(frame.vpl_count) * frame.scene_area) / (PI * frame.splat_threshold * total)
        : 0.0;
    return v;
}

// E_i(x) at receiver x (unit normal n), in W/m²; zero outside the VPL's
// lobe when splats are bounded, so that the result does not depend on the
// rasterised shape (any shape holding the lobe gives the same image); with
// visibility, times V(x, x_i) where the kernel is positive.
vec3 sii_irradiance(Vpl v, vec3 x, vec3 n) {
    if (sii_bounded()) {
        vec3 d = x - v.position;
        float d2 = dot(d, d);
        // d ≤ R √cosθ_p ⇔ d³ ≤ R² (n_p·d).
        if (d2 * sqrt(d2) > v.radius2 * dot(v.normal, d)) return vec3(0.0);
    }
    float kernel = vpl_kernel(x, n, v.position, v.area, v.normal);
#if VPL_VISIBILITY == VISIBILITY_RAYS
    if (kernel > 0.0) kernel *= vpl_visibility_ray(x, n, v.position, normalize(v.normal));
#elif VPL_VISIBILITY == VISIBILITY_ISM
    if (kernel > 0.0) kernel *= vpl_visibility_ism(v.index, x, n, v.position, normalize(v.normal));
#endif
    return v.flux * kernel;
}

#if VPL_VISIBILITY == VISIBILITY_RAYS
// With rays, the batched form of sii_irradiance: v is listed for the next
// visibility_flush where its kernel is positive.
void sii_defer(Vpl v, vec3 x, vec3 n) {
    if (sii_bounded()) {
        vec3 d = x - v.position;
        float d2 = dot(d, d);
        if (d2 * sqrt(d2) > v.radius2 * dot(v.normal, d)) return;
    }
    float kernel = vpl_kernel(x, n, v.position, v.area, v.normal);
    if (kernel > 0.0) visibility_defer(v.flux * kernel, v.position, normalize(v.normal));
}
#endif

// The SII estimate at x: every VPL, in order (the upsample's recomputation).
vec3 sii_sum(vec3 x, vec3 n) {
    vec3 sum = vec3(0.0);
    uint done = 0u;
#if VPL_VISIBILITY == VISIBILITY_RAYS
    uint listed = 0u;
    for (int i = 0; i < int(frame.vpl_count); ++i) {
        Vpl v = sii_vpl(i);
        if (max(v.flux.r, max(v.flux.g, v.flux.b)) > 0.0) sii_defer(v, x, n);
        done += 1u;
        visibility_step(x, n, listed, sum);
    }
    sum += visibility_flush(x, n);
#else
    for (int i = 0; i < int(frame.vpl_count); ++i) {
        Vpl v = sii_vpl(i);
        if (max(v.flux.r, max(v.flux.g, v.flux.b)) > 0.0) sum += sii_irradiance(v, x, n);
        done += 1u;
    }
#endif
    vpl_loop_ran(done, frame.vpl_count);
    return sum;
}

#endif

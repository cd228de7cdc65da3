// Where a ray leaves a surface: the ground truth's rays (trace.comp) and
// the VPL estimators' shadow rays (visibility.glsl) start off their
// surfaces the same way.
#ifndef RAY_OFFSET_GLSL
#define RAY_OFFSET_GLSL
#include "frame.glsl"

// Units in the last place of each coordinate the origin moves off its
// surface, weighted by the normal's component: above the rounding of a
// point (the G-buffer's interpolated position, a hit rebuilt from its
// barycentrics: a step or two of each of its own coordinates).
const float OFFSET_ULPS = 2.0;

// Origins this invocation computed that were not finite (a non-finite
// point or normal): the including shader adds them to its counters
// (timings.json), and every render's tests fail on any.
uint ray_non_finite_origins = 0u;

// The spacing of floats at |x| (its unit in the last place): 2^(e − 23)
// for x's exponent e, at least the smallest normal float's (±0 and
// subnormals included). Exact: built from x's exponent bits.
float ulp_of(float x) {
    uint exponent = max(floatBitsToUint(x) & 0x7f800000u, 24u << 23);
    return uintBitsToFloat(exponent - (23u << 23));
}

// A ray's origin off the surface at p along its unit normal n. The point's
// rounding moves it off its plane by about half an ulp of each coordinate
// weighted by n's component there, Σ |n_c|·ulp(p_c) / 2; the origin moves
// OFFSET_ULPS × Σ |n_c|·ulp(p_c) along n, plus 1e-6 × the scene's diagonal for a
// point near the origin, whose ulps are tiny. Computed in floats, with no
// bit arithmetic on p: ±0 and every sign step the same way, and a normal
// component too small to step its coordinate still counts through the
// others (Wächter and Binder's per-coordinate integer steps, Ray Tracing
// Gems ch. 6, truncate components under 1/256 to no step, and stepped
// the bits of ±0 into NaN here). The sum's own rounding, at most half an
// ulp of each coordinate, is within the margin.
vec3 offset_point(vec3 p, vec3 n) {
    vec3 ulps = vec3(ulp_of(p.x), ulp_of(p.y), ulp_of(p.z));
    float along = OFFSET_ULPS * dot(abs(n), ulps) + 1e-6 * frame.scene_diagonal;
    vec3 q = p + n * along;
    if (any(isnan(q)) || any(isinf(q))) ray_non_finite_origins += 1u;
    return q;
}

#endif

// Where a ray leaves a surface: the ground truth's rays (trace.comp) and
// the VPL estimators' shadow rays (visibility.glsl) start off their
// surfaces the same way.
#ifndef RAY_OFFSET_GLSL
#define RAY_OFFSET_GLSL
#include "frame.glsl"

// Float steps each coordinate of a ray's origin moves off its surface:
// above the rounding of a point (the G-buffer's interpolated position, a
// hit rebuilt from its barycentrics: a step or two of its own coordinates).
const int OFFSET_STEPS = 4;

// A ray's origin off the surface at p along its unit normal n: OFFSET_STEPS
// float steps of each coordinate, scaled by n's component (Wächter and
// Binder, Ray Tracing Gems, ch. 6), so that the offset follows the
// rounding of p wherever the scene sits, plus 1e-6 × the scene's diagonal
// for a point near the origin, whose steps are tiny. (It was 1e-5 × the
// diagonal + 6e-5 × max|p|, about 500 steps: 6 cm for a scene at 1 km.)
vec3 offset_point(vec3 p, vec3 n) {
    ivec3 steps = ivec3(float(OFFSET_STEPS) * n);
    // Away from zero for a positive coordinate, toward it for a negative one.
    ivec3 signed_steps = mix(steps, -steps, lessThan(p, vec3(0.0)));
    vec3 q = intBitsToFloat(floatBitsToInt(p) + signed_steps);
    return q + n * (1e-6 * frame.scene_diagonal);
}

#endif

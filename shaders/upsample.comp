#version 460
// `upsample` of the RSM gather and the exhaustive sum (common/upsample.glsl).
#define USE_RSM_OFFSETS
#include "vpl.glsl"

vec3 upsample_recompute(vec3 x, vec3 n) {
    return uint(frame.gather.w + 0.5) == ESTIMATOR_EXHAUSTIVE ? rsm_exhaustive(x, n) : rsm_gather(x, n);
}

#include "upsample.glsl"

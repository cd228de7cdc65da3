#version 460
// `upsample`'s recomputation (common/upsample.glsl) of the RSM gather and
// the exhaustive sum.
#define USE_RSM_OFFSETS
#include "vpl.glsl"
#include "upsample.glsl"

// The exhaustive sum over this dispatch's band of RSM rows (UpsamplePush),
// or the whole gather (one band).
vec3 upsample_recompute(vec3 x, vec3 n) {
    if (frame.upsample_estimator == ESTIMATOR_EXHAUSTIVE) return rsm_sum_rows(x, n, push.layer, push.row_begin, push.row_end);
    return rsm_gather(x, n);
}

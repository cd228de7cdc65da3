#version 460
// `upsample`'s recomputation (common/upsample.glsl) of SII: pixels with no
// valid neighbour sum every selected VPL, as the splats would have.
#include "sii.glsl"
#include "upsample.glsl"

vec3 upsample_recompute(vec3 x, vec3 n) {
    return sii_sum(x, n);
}

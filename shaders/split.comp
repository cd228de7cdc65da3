#version 460
// `split`, direct: one invocation per split-buffer pixel computes the
// indirect pixel it holds and copies that pixel's G-buffer sample (the
// output pixel under its centre, as the lighting reads it).
#include "interleave.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 0) uniform sampler2D gbuffer_position;
layout(set = 1, binding = 1) uniform sampler2D gbuffer_normal;
layout(set = 1, binding = 2, rgba32f) uniform writeonly image2D split_position;
layout(set = 1, binding = 3, rgba16f) uniform writeonly image2D split_normal;

void main() {
    ivec2 s = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(uvec2(s), frame.indirect_size))) return;
    ivec2 src = indirect_source_pixel(unsplit_pixel(s));
    imageStore(split_position, s, texelFetch(gbuffer_position, src, 0));
    imageStore(split_normal, s, texelFetch(gbuffer_normal, src, 0));
}

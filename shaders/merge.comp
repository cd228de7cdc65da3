#version 460
// `merge`, direct: one invocation per indirect pixel copies its lit value
// from where the split put it.
#include "interleave.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 0) uniform sampler2D lit;
layout(set = 1, binding = 1, rgba32f) uniform writeonly image2D merged;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(uvec2(p), frame.indirect_size))) return;
    imageStore(merged, p, texelFetch(lit, split_pixel(p), 0));
}

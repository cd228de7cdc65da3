#version 460
// `udiv_probe` (tests only): udiv and umod (shaders/common/udiv.glsl) of
// each (n, d) pair of a buffer, written back for tests/udiv.rs to compare
// with integer division.
#include "udiv.glsl"

layout(local_size_x = 64) in;
layout(set = 1, binding = 0, std430) readonly buffer Pairs { uvec2 pairs[]; };
layout(set = 1, binding = 1, std430) writeonly buffer Quotients { uvec2 quotients[]; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pairs.length()) return;
    uvec2 p = pairs[i];
    quotients[i] = uvec2(udiv(p.x, p.y), umod(p.x, p.y));
}

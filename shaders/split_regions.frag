#version 460
// `split`, remap, first pass (`split.regions`, Segovia et al. 2006): each
// pixel copies the position and normal of the G-buffer pixel that stands for
// the indirect pixel its lookup texel names (frame.glsl's
// indirect_source_pixel), into that pixel's place in its local block.
#include "frame.glsl"

layout(set = 1, binding = 0) uniform usampler2D lookup;
layout(set = 1, binding = 1) uniform sampler2D source_position;
layout(set = 1, binding = 2) uniform sampler2D source_normal;
layout(location = 0) out vec4 out_position;
layout(location = 1) out vec4 out_normal;

void main() {
    ivec2 at = indirect_source_pixel(ivec2(texelFetch(lookup, ivec2(gl_FragCoord.xy), 0).xy));
    out_position = texelFetch(source_position, at, 0);
    out_normal = texelFetch(source_normal, at, 0);
}

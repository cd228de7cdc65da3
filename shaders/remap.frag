#version 460
// `merge`, remap: one of its two passes, the reverse of the split's. Each
// pixel copies the texel its lookup texel names.
layout(set = 1, binding = 0) uniform usampler2D lookup;
layout(set = 1, binding = 1) uniform sampler2D source;
layout(location = 0) out vec4 out_value;

void main() {
    out_value = texelFetch(source, ivec2(texelFetch(lookup, ivec2(gl_FragCoord.xy), 0).xy), 0);
}

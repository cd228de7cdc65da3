#version 460
// `blur`: one axis of the separable, geometry-aware Gaussian over the
// merged indirect buffer. From each pixel it walks out `radius` pixels
// each way along `step`, stopping at the first discontinuity (a pixel on
// another surface contributes nothing), and normalises by the weights it
// used. The radius covers the pattern along the axis (src/passes/blur.rs).
#include "frame.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 0) uniform sampler2D source;
layout(set = 1, binding = 1) uniform usampler2D discontinuity;
layout(set = 1, binding = 2, rgba32f) uniform writeonly image2D target;
layout(push_constant) uniform BlurPush {
    ivec2 step;
    int radius;
    float sigma;
} blur;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(uvec2(p), frame.indirect_size))) return;
    // Bit 0: an edge to the right; bit 1: below.
    uint edge = blur.step.x != 0 ? 1u : 2u;
    float falloff = blur.sigma > 0.0 ? -0.5 / (blur.sigma * blur.sigma) : 0.0;
    vec3 sum = texelFetch(source, p, 0).rgb;
    float total = 1.0;
    ivec2 q = p;
    for (int i = 1; i <= blur.radius; ++i) {
        if ((texelFetch(discontinuity, q, 0).x & edge) != 0u) break;
        q += blur.step;
        float w = exp(float(i * i) * falloff);
        sum += w * texelFetch(source, q, 0).rgb;
        total += w;
    }
    q = p;
    for (int i = 1; i <= blur.radius; ++i) {
        ivec2 back = q - blur.step;
        if (any(lessThan(back, ivec2(0))) || (texelFetch(discontinuity, back, 0).x & edge) != 0u) break;
        q = back;
        float w = exp(float(i * i) * falloff);
        sum += w * texelFetch(source, q, 0).rgb;
        total += w;
    }
    imageStore(target, p, vec4(sum / total, 1.0));
}

#version 460
// Outgoing radiance ρ(E_direct + E_indirect)/π plus what the surface emits, exposure, ACES tone map; the
// sRGB attachment encodes.
#include "frame.glsl"

layout(set = 1, binding = 0) uniform sampler2D direct_irradiance;
layout(set = 1, binding = 1) uniform sampler2D indirect_irradiance;
layout(set = 1, binding = 2) uniform sampler2D gbuffer_albedo;
layout(set = 1, binding = 3) uniform sampler2D gbuffer_normal;
// The radiance emitted towards the camera, over frame.emission_unit.
layout(set = 1, binding = 4) uniform sampler2D gbuffer_emission;

layout(location = 0) out vec4 out_color;

vec3 aces(vec3 x) {
    // Narkowicz's fit of the ACES filmic curve.
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    if (texelFetch(gbuffer_normal, px, 0).w == 0.0) {
        out_color = vec4(0.0, 0.0, 0.0, 1.0);
        return;
    }
    vec3 e = texelFetch(direct_irradiance, px, 0).rgb + texelFetch(indirect_irradiance, px, 0).rgb;
    vec3 radiance = texelFetch(gbuffer_albedo, px, 0).rgb * e / PI
        + texelFetch(gbuffer_emission, px, 0).rgb * frame.emission_unit;
    out_color = vec4(aces(radiance * frame.exposure), 1.0);
}

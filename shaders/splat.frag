#version 460
// `splat`: one VPL's irradiance at the G-buffer pixel an indirect pixel
// stands for, added to the indirect buffer by the blend stage.
#include "sii.glsl"
#include "subset.glsl"

layout(early_fragment_tests) in;
layout(location = 0) flat in vec4 in_position;
layout(location = 1) flat in vec3 in_normal;
layout(location = 2) flat in vec4 in_flux;
layout(location = 3) flat in uint in_index;
layout(location = 0) out vec4 out_indirect;

void main() {
    ivec2 src = receiver_pixel(ivec2(gl_FragCoord.xy));
    vec4 normal = texelFetch(gbuffer_normal, src, 0);
    if (normal.w == 0.0) {
        out_indirect = vec4(0.0);
        return;
    }
    Vpl v;
    v.index = in_index;
    v.position = in_position.xyz;
    v.area = in_position.w;
    v.normal = in_normal;
    v.flux = in_flux.rgb;
    v.radius2 = in_flux.w;
    vec3 x = texelFetch(gbuffer_position, src, 0).xyz;
    out_indirect = vec4(sii_irradiance(v, x, normalize(normal.xyz)), 0.0);
    visibility_count(VISIBILITY_STAGE_LIGHTING, uint(gl_FragCoord.x) + uint(gl_FragCoord.y));
}

#version 460
// `splat_depth`: the depth of the receiver each indirect pixel stands for
// (its G-buffer pixel's), which the splats are depth-tested against; one
// draw per lighting draw, for its tile's receivers.
#include "vpl.glsl"
#include "subset.glsl"

void main() {
    ivec2 src = receiver_pixel(ivec2(gl_FragCoord.xy));
    if (texelFetch(gbuffer_normal, src, 0).w == 0.0) {
        gl_FragDepth = 1.0;
        return;
    }
    vec4 clip = frame.view_proj * vec4(texelFetch(gbuffer_position, src, 0).xyz, 1.0);
    gl_FragDepth = clamp(clip.z / clip.w, 0.0, 1.0);
}

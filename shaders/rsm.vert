#version 460
// The scene from a light, into one layer of the RSM (of any light's).
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
// COLOR_0 (white where the scene has none).
layout(location = 3) in vec4 in_color;

layout(push_constant) uniform RsmPush {
    vec4 base_color;
    uint layer;
    float alpha_cutoff;
} push;

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec2 v_uv;
layout(location = 3) out vec4 v_color;

void main() {
    // Interpolated relative to the camera, near the scene, as the
    // G-buffer's (gbuffer.vert): the fragment shader adds it back.
    v_position = in_position - frame.camera_position;
    v_normal = in_normal;
    v_uv = in_uv;
    v_color = in_color;
    gl_Position = map_layers.layer[push.layer].view_proj * vec4(in_position, 1.0);
}

#version 460
// Depth-only rendering from the light, into one shadow-map layer.
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(push_constant) uniform ShadowPush {
    uint layer;
} shadow_push;

void main() {
    gl_Position = frame.light_view_proj[shadow_push.layer] * vec4(in_position, 1.0);
}

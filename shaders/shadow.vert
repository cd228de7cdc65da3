#version 460
// Depth-only rendering from a light, into one shadow-map layer (of any light's).
#include "frame.glsl"

layout(location = 0) in vec3 in_position;
layout(push_constant) uniform ShadowPush {
    uint layer;
} shadow_push;

void main() {
    gl_Position = map_layers.layer[shadow_push.layer].view_proj * vec4(in_position, 1.0);
}

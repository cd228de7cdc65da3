#version 460
// The shadow map's alpha-masked surfaces (glTF MASK): depth from the light
// (vertex shader rsm.vert) where the base colour's alpha reaches the
// material's cutoff; opaque surfaces are drawn without a fragment shader.
#include "material.glsl"

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;
// COLOR_0, multiplying the base colour (glTF).
layout(location = 3) in vec4 v_color;

layout(set = 1, binding = 0) uniform sampler2D base_color_texture;
layout(push_constant) uniform RsmPush {
    vec4 base_color;
    uint layer;
    float alpha_cutoff;
} push;

void main() {
    if (alpha_cut(push.base_color.a * v_color.a, push.alpha_cutoff, base_color_texture, v_uv)) discard;
}

#version 460
// The viewer's `display` stage: one of the frame's buffers, made visible.
// Positions map the scene's bounds to [0,1]³, normals n/2+1/2, irradiance
// E·exposure/π through the composite's tone map (a white surface), flux
// through the same curve, discontinuity edges red (right) and green
// (below). The sRGB attachment encodes.
layout(set = 0, binding = 0) uniform sampler2D plain;
layout(set = 0, binding = 1) uniform sampler2DArray layered;
layout(set = 0, binding = 2) uniform usampler2D edges;
// The viewer's live timings: text coverage, drawn over the top-left corner.
layout(set = 0, binding = 3) uniform sampler2D overlay;

layout(push_constant) uniform DisplayPush {
    vec4 bounds_min;
    vec4 bounds_max;
    uvec4 mode;
    vec4 scale;
    uvec4 overlay;
} display;

layout(location = 0) in vec2 in_uv;
layout(location = 0) out vec4 out_color;

const uint DISPLAY_COLOR = 0;
const uint DISPLAY_POSITION = 1;
const uint DISPLAY_NORMAL = 2;
const uint DISPLAY_IRRADIANCE = 3;
const uint DISPLAY_EDGES = 4;
const uint DISPLAY_FLUX = 5;

vec3 aces(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

// Nearest texel of the shown image under this pixel (the image may be
// smaller than the window: the indirect buffer, the RSM).
ivec2 texel(ivec2 size) {
    return clamp(ivec2(in_uv * vec2(size)), ivec2(0), size - 1);
}

vec3 shown() {
    uint mode = display.mode.x;
    if (mode == DISPLAY_EDGES) {
        uint e = texelFetch(edges, texel(textureSize(edges, 0)), 0).r;
        return vec3(float(e & 1u), float((e >> 1) & 1u), 0.0);
    }
    vec4 v;
    if (display.mode.y == 1u) {
        ivec3 size = textureSize(layered, 0);
        v = texelFetch(layered, ivec3(texel(size.xy), int(display.mode.z)), 0);
    } else {
        v = texelFetch(plain, texel(textureSize(plain, 0)), 0);
    }
    vec3 c;
    if (mode == DISPLAY_POSITION) {
        vec3 extent = max(display.bounds_max.xyz - display.bounds_min.xyz, vec3(1e-6));
        c = v.w == 0.0 && v.xyz == vec3(0.0) ? vec3(0.0) : clamp((v.xyz - display.bounds_min.xyz) / extent, 0.0, 1.0);
    } else if (mode == DISPLAY_NORMAL) {
        c = dot(v.xyz, v.xyz) == 0.0 ? vec3(0.0) : v.xyz * 0.5 + 0.5;
    } else if (mode == DISPLAY_IRRADIANCE || mode == DISPLAY_FLUX) {
        c = aces(max(v.rgb, vec3(0.0)) * display.scale.x);
    } else {
        c = v.rgb;
    }
    return c;
}

void main() {
    vec3 c = shown();
    ivec2 px = ivec2(gl_FragCoord.xy);
    if (display.overlay.z != 0u && all(lessThan(uvec2(px), display.overlay.xy))) {
        // Darkened behind the text so that it reads over any buffer.
        float text = texelFetch(overlay, px, 0).r;
        c = mix(c * 0.3, vec3(1.0), text);
    }
    if (display.overlay.w != 0u) {
        // A UNORM target: encode sRGB here (an _SRGB one encodes itself).
        c = mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
    }
    out_color = vec4(c, 1.0);
}

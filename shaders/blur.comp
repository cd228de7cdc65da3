#version 460
// `blur`: one axis of the separable, geometry-aware reconstruction of the
// lit sub-buffers (src/passes/blur.rs). From each pixel it walks out
// `radius` pixels each way along `step`, stopping at the first
// discontinuity (a pixel on another surface contributes nothing), and
// normalises by the weights it used. The weights: a Gaussian of σ
// (--reconstruction gaussian, the thesis'), or (--reconstruction box) the
// box over exactly the pattern's n pixels along the axis convolved with
// itself, a tent whose weights of every residue mod n sum alike (the box:
// 1 within ⌊n/2⌋, and for even n its n + 1 pixels' two ends 1/2; the tent:
// n − |k| for odd n, |k| < n; for even n, n − 1/2 at 0, n − |k| for
// 0 < |k| < n, 1/4 at ±n). The box's horizontal pass reads the lit
// sub-buffers where each pixel lies in them (the merge, folded in),
// stepping the split coordinate without division.
#include "frame.glsl"
#include "interleave.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 1, binding = 0) uniform sampler2D source;
layout(set = 1, binding = 1) uniform usampler2D discontinuity;
layout(set = 1, binding = 2, rgba32f) uniform writeonly image2D target;
layout(push_constant) uniform BlurPush {
    ivec2 step;
    int radius;
    float sigma;
    // 1: the box's tent (else the Gaussian's weights).
    uint box_weights;
    // The pattern's size n along the axis (the tent's).
    uint box_size;
    // 1: `source` holds the lit sub-buffers (horizontal passes only).
    uint source_split;
    uint pad;
} blur;

// Pixel x of the row along the axis, and where it lies in the sub-buffers:
// residue i, quotient a (x = a·n + i), split coordinate i·q + min(i, rem) + a.
int n, q, rem;

int split_of(int i, int a) {
    return i * q + min(i, rem) + a;
}

vec3 fetch(ivec2 p, int i, int a, int row) {
    if (blur.source_split != 0u) return texelFetch(source, ivec2(split_of(i, a), row), 0).rgb;
    return texelFetch(source, p, 0).rgb;
}

float weight(int k, float falloff) {
    if (blur.box_weights == 0u) return exp(float(k * k) * falloff);
    int size = int(blur.box_size);
    if ((size & 1) == 1) return float(size - k);
    return k == 0 ? float(size) - 0.5 : k == size ? 0.25 : float(size - k);
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(uvec2(p), frame.indirect_size))) return;
    n = int(frame.interleave_pattern.x);
    int size = int(frame.indirect_size.x);
    q = int(udiv(uint(size), uint(n)));
    rem = size - q * n;
    int i0 = 0, a0 = 0, row = 0;
    if (blur.source_split != 0u) {
        a0 = int(udiv(uint(p.x), uint(n)));
        i0 = p.x - a0 * n;
        row = int(interleave_split(uint(p.y), frame.indirect_size.y, frame.interleave_pattern.y));
    }
    // Bit 0: an edge to the right; bit 1: below.
    uint edge = blur.step.x != 0 ? 1u : 2u;
    float falloff = blur.sigma > 0.0 ? -0.5 / (blur.sigma * blur.sigma) : 0.0;
    float centre = weight(0, falloff);
    vec3 sum = centre * fetch(p, i0, a0, row);
    float total = centre;
    ivec2 s = p;
    int i = i0, a = a0;
    for (int k = 1; k <= blur.radius; ++k) {
        if ((texelFetch(discontinuity, s, 0).x & edge) != 0u) break;
        s += blur.step;
        if (++i == n) {
            i = 0;
            ++a;
        }
        float w = weight(k, falloff);
        sum += w * fetch(s, i, a, row);
        total += w;
    }
    s = p;
    i = i0;
    a = a0;
    for (int k = 1; k <= blur.radius; ++k) {
        ivec2 back = s - blur.step;
        if (any(lessThan(back, ivec2(0))) || (texelFetch(discontinuity, back, 0).x & edge) != 0u) break;
        s = back;
        if (--i < 0) {
            i = n - 1;
            --a;
        }
        float w = weight(k, falloff);
        sum += w * fetch(s, i, a, row);
        total += w;
    }
    imageStore(target, p, vec4(sum / total, 1.0));
}

#version 460
// `blur`: one axis of the separable, geometry-aware reconstruction of the
// lit sub-buffers (src/passes/blur.rs). From each pixel it finds how far
// its surface runs each way along `step` (up to `radius` pixels, stopping
// at the first discontinuity: a pixel on another surface contributes
// nothing), then sums the pixels there. The weights: a Gaussian of σ
// (--reconstruction gaussian, the thesis'), normalised by the weights
// kept; or (--reconstruction box) one per residue mod n, the pattern's size
// along the axis: each residue present on the surface within n − 1 pixels
// weighs 1 and the residues present are averaged (see main). The box's
// horizontal pass reads the lit sub-buffers where each pixel lies in them
// (the merge, folded in), stepping the split coordinate without division.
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
    // 1: the box's per-residue weights (else the Gaussian's).
    uint box_weights;
    // The pattern's size along the axis (the box's).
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

// The pixel `offset` pixels along the axis from p (residue i0, quotient a0
// of p.x in the split row `row`). Only the box reads split sources, within
// n − 1 pixels, so each loop below turns at most once.
vec3 at(ivec2 p, int offset, int i0, int a0, int row) {
    int i = i0 + offset, a = a0;
    if (blur.source_split != 0u) {
        while (i < 0) {
            i += n;
            --a;
        }
        while (i >= n) {
            i -= n;
            ++a;
        }
    }
    return fetch(p + offset * blur.step, i, a, row);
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
    // How far the pixel's surface runs each way along the axis, up to the radius.
    int forward = 0, backward = 0;
    for (ivec2 s = p; forward < blur.radius && (texelFetch(discontinuity, s, 0).x & edge) == 0u; s += blur.step) ++forward;
    for (ivec2 s = p - blur.step; backward < blur.radius && all(greaterThanEqual(s, ivec2(0)))
         && (texelFetch(discontinuity, s, 0).x & edge) == 0u; s -= blur.step) ++backward;
    vec3 sum = fetch(p, i0, a0, row);
    float total = 1.0;
    if (blur.box_weights != 0u) {
        // The box: each residue mod n (box) is one subset's estimate. The
        // pixel's own residue is its own value; each other residue present
        // is interpolated linearly between its nearest pixels on the
        // surface either side (at −d and n − d), or, where the surface ends
        // on one side, is its nearest pixel on the other. The residues
        // present are averaged: every one weighs 1 at every pixel, at an
        // edge as in the open, where this is the tent n − |k| (the box over
        // the n residues convolved with itself). Every weight is positive:
        // the result lies within its inputs' range. (Extrapolating a residue
        // from its two nearest pixels on one side instead was tried: it can
        // go below zero, and it amplified rsm's noise; docs/measurements.md.)
        int box = int(blur.box_size);
        float inv_box = 1.0 / float(box);
        for (int d = 1; d < box; ++d) {
            int e = box - d;
            float t = float(d) * inv_box, u = float(e) * inv_box;
            if (d <= backward && e <= forward) {
                sum += u * at(p, -d, i0, a0, row) + t * at(p, e, i0, a0, row);
            } else if (d <= backward) {
                sum += at(p, -d, i0, a0, row);
            } else if (e <= forward) {
                sum += at(p, e, i0, a0, row);
            } else {
                continue;
            }
            total += 1.0;
        }
    } else {
        // The Gaussian (the thesis'): its weights, normalised by those kept.
        float falloff = blur.sigma > 0.0 ? -0.5 / (blur.sigma * blur.sigma) : 0.0;
        for (int k = 1; k <= forward; ++k) {
            float w = exp(float(k * k) * falloff);
            sum += w * at(p, k, i0, a0, row);
            total += w;
        }
        for (int k = 1; k <= backward; ++k) {
            float w = exp(float(k * k) * falloff);
            sum += w * at(p, -k, i0, a0, row);
            total += w;
        }
    }
    imageStore(target, p, vec4(sum / total, 1.0));
}

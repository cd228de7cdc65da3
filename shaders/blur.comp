#version 460
// `blur`: one axis of the separable, geometry-aware reconstruction of the
// lit sub-buffers (src/passes/blur.rs). Each pixel's surface runs some way
// each way along the axis (up to `radius` pixels, stopping at the first
// discontinuity: a pixel on another surface contributes nothing); the
// pixel is a weighted mean of the pixels there. The weights: a Gaussian of
// σ (--reconstruction gaussian, the thesis'), normalised by the weights
// kept; or (--reconstruction box) one per residue mod n, the pattern's size
// along the axis: each residue present on the surface within n − 1 pixels
// weighs 1 and the residues present are averaged (see main). The
// box's horizontal pass reads the lit sub-buffers where each pixel lies in
// them (the merge, folded in).
//
// Each invocation walks RUN pixels of one line (a row of a horizontal
// pass, a column of a vertical one), keeping the 2·REACH + 1 values around
// the pixel in registers and the edges among them as bit masks: each
// pixel loads one value and one edge (plus 2·REACH per walk), whatever the
// pattern, and its weights are arithmetic on registers. (A pixel per
// invocation loading its 2n − 1 values and up to 2n − 2 edges cost 26 times
// the composite per pixel on lavapipe at 8x8, running sums in shared memory
// 20 times, lavapipe loading shared memory one lane at a time; this, 2.8
// times; docs/measurements.md.) REACH is fixed per build (build.rs VARIANTS:
// blur.reachR.comp), the least of 1, 3, 7, 15, 31, 63 that holds the
// radius; taps beyond the radius weigh 0.
#extension GL_EXT_control_flow_attributes : require
#include "frame.glsl"
#include "interleave.glsl"

#ifndef REACH
#define REACH 7
#endif
#define WINDOW (2 * REACH + 1)

// Fixed per pass (specialization constants, so that lavapipe, which runs
// both sides of every branch, compiles only the one taken): the axis;
// whether `source` holds the lit sub-buffers (horizontal passes of the
// box); the box's weights (else the Gaussian's).
layout(constant_id = 0) const uint HORIZONTAL = 1u;
layout(constant_id = 1) const uint SOURCE_SPLIT = 0u;
layout(constant_id = 2) const uint BOX = 1u;
// Pixels each invocation walks (src/passes/blur.rs `run_length`: long on a
// CPU, where the 2·REACH + 1 loads that start a walk are its overhead;
// short on a GPU, which needs the invocations).
layout(constant_id = 3) const int RUN = 32;

layout(local_size_x = 32) in;
layout(set = 1, binding = 0) uniform sampler2D source;
// The edges (horizontal passes; the vertical pass reads them from the
// horizontal's output, which keeps them in its alpha).
layout(set = 1, binding = 1) uniform usampler2D discontinuity;
layout(set = 1, binding = 2, rgba32f) uniform writeonly image2D target;
// `step`, `box_weights` and `source_split` are what HORIZONTAL, BOX and
// SOURCE_SPLIT are specialized from (src/passes/blur.rs); the shader reads
// the constants.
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

// Bit masks of REACH + 1 bits: one word where that fits, else two (bits
// 0–31, 32–63).
#if REACH < 32
#define Mask uint
Mask mask_shift_up(Mask m, uint low_bit) {
    return (m << 1) | low_bit;
}
Mask mask_shift_down(Mask m) {
    return m >> 1;
}
Mask mask_bit(int i) {
    return 1u << i;
}
// The lowest `count` bits (count ≤ 32).
Mask mask_low(int count) {
    return count >= 32 ? 0xffffffffu : (1u << count) - 1u;
}
uint mask_first_bit(Mask m) {
    return m & 1u;
}
// The lowest set bit, or `none` where none is.
int mask_lowest(Mask m, int none) {
    return m != 0u ? findLSB(m) : none;
}
#else
#define Mask uvec2
Mask mask_shift_up(Mask m, uint low_bit) {
    return uvec2((m.x << 1) | low_bit, (m.y << 1) | (m.x >> 31));
}
Mask mask_shift_down(Mask m) {
    return uvec2((m.x >> 1) | (m.y << 31), m.y >> 1);
}
Mask mask_bit(int i) {
    return i < 32 ? uvec2(1u << i, 0u) : uvec2(0u, 1u << (i - 32));
}
// The lowest `count` bits (0 ≤ count ≤ 64).
Mask mask_low(int count) {
    uint low = count >= 32 ? 0xffffffffu : (1u << count) - 1u;
    uint high = count >= 64 ? 0xffffffffu : (count > 32 ? (1u << (count - 32)) - 1u : 0u);
    return uvec2(low, high);
}
uint mask_first_bit(Mask m) {
    return m.x & 1u;
}
// The lowest set bit, or `none` where none is.
int mask_lowest(Mask m, int none) {
    return m.x != 0u ? findLSB(m.x) : (m.y != 0u ? 32 + findLSB(m.y) : none);
}
#endif

// One pixel of the line: its value, whether its surface ends after it (an
// edge to the next pixel, the buffer's end, or outside the buffer), and
// its edges texel (which the horizontal pass passes on).
struct Texel {
    vec3 value;
    uint edge;
    uint edges;
};

const bool horizontal = HORIZONTAL != 0u;
int along, line, split_row;
// Where the next pixel fetched lies in the split row (SOURCE_SPLIT): pixel
// v = a·n + i is at i·q + min(i, rem) + a (common/interleave.glsl), stepped
// along without division.
int split_n, split_q, split_rem, split_i, split_a;

// Pixel u of the line; called for u, u + 1, … in turn.
Texel fetch(int u) {
    // Every lane loads (from a clamped pixel), then those outside keep nothing.
    bool inside = u >= 0 && u < along && line >= 0;
    int v = clamp(u, 0, along - 1), l = max(line, 0);
    ivec2 p = horizontal ? ivec2(v, l) : ivec2(l, v);
    ivec2 src = p;
    if (SOURCE_SPLIT != 0u) {
        src = ivec2(split_i * split_q + min(split_i, split_rem) + split_a, split_row);
        // The next call's pixel, clamp(u + 1), is one further where u + 1 ∈ [1, along).
        if (u >= 0 && u + 1 < along) {
            ++split_i;
            if (split_i == split_n) {
                split_i = 0;
                ++split_a;
            }
        }
    }
    vec4 texel = texelFetch(source, src, 0);
    uint edges = horizontal ? texelFetch(discontinuity, p, 0).x : uint(texel.a);
    bool edge = (edges & (horizontal ? 1u : 2u)) != 0u;
    return Texel(inside ? texel.rgb : vec3(0.0), inside && !edge ? 0u : 1u, edges);
}

void main() {
    ivec2 size = ivec2(frame.indirect_size);
    along = horizontal ? size.x : size.y;
    int lines = horizontal ? size.y : size.x;
    line = int(gl_GlobalInvocationID.x);
    if (line >= lines) line = -1;
    split_row = 0;
    if (SOURCE_SPLIT != 0u && line >= 0) {
        split_row = int(interleave_split(uint(line), frame.indirect_size.y, frame.interleave_pattern.y));
    }
    int first = int(gl_WorkGroupID.y) * RUN;
    if (SOURCE_SPLIT != 0u) {
        split_n = int(frame.interleave_pattern.x);
        split_q = int(udiv(uint(along), uint(split_n)));
        split_rem = along - split_q * split_n;
        int v = clamp(first - 1 - REACH, 0, along - 1);
        split_a = int(udiv(uint(v), uint(split_n)));
        split_i = v - split_a * split_n;
    }

    // The window: window[REACH + k] is the pixel c + k. `ahead` bit k: an
    // edge after c + k (k ≤ REACH); `behind` bit k: after c − 1 − k (k <
    // REACH). Before the walk, c = first − 1 and the pixels up to
    // c + REACH are in; outside the buffer every pixel is its own surface.
    vec3 window[WINDOW];
    [[unroll]] for (int k = 0; k < WINDOW; ++k) window[k] = vec3(0.0);
    Mask ahead = mask_low(REACH + 1), behind = mask_low(REACH);
    // Horizontal passes: bit k, an edge below c + k, passed on to the
    // vertical pass in the alpha of the pixel's output.
    Mask below = mask_low(0);
    for (int u = first - 1 - REACH; u < first + REACH; ++u) {
        Texel t = fetch(u);
        [[unroll]] for (int k = 0; k + 1 < WINDOW; ++k) window[k] = window[k + 1];
        window[WINDOW - 1] = t.value;
        behind = mask_shift_up(behind, mask_first_bit(ahead));
        ahead = mask_shift_down(ahead);
        if (t.edge != 0u) ahead |= mask_bit(REACH);
        below = mask_shift_down(below);
        if ((t.edges & 2u) != 0u) below |= mask_bit(REACH);
    }
    behind &= mask_low(REACH);

    int n = int(blur.box_size), radius = blur.radius;
    float inv_n = 1.0 / float(max(n, 1));
    float falloff = blur.sigma > 0.0 ? -0.5 / (blur.sigma * blur.sigma) : 0.0;
    Mask behind_bits = mask_low(REACH);
    for (int c = first; c < min(first + RUN, along); ++c) {
        Texel t = fetch(c + REACH);
        [[unroll]] for (int k = 0; k + 1 < WINDOW; ++k) window[k] = window[k + 1];
        window[WINDOW - 1] = t.value;
        behind = mask_shift_up(behind, mask_first_bit(ahead)) & behind_bits;
        ahead = mask_shift_down(ahead);
        if (t.edge != 0u) ahead |= mask_bit(REACH);
        below = mask_shift_down(below);
        if ((t.edges & 2u) != 0u) below |= mask_bit(REACH);

        // How far the pixel's surface runs each way, up to the radius.
        int f = min(mask_lowest(ahead, REACH), radius);
        int b = min(mask_lowest(behind, REACH), radius);
        vec3 sum = window[REACH];
        float total = 1.0;
        if (BOX != 0u) {
            // The box: each residue mod n is one subset's estimate. The
            // pixel's own residue is its own value; the residue d behind
            // (and n − d ahead) is interpolated linearly between its
            // nearest pixels on the surface either side, weights (n − d)/n
            // and d/n, or, where the surface ends on one side, is its nearest
            // pixel on the other, weight 1. The residues present are
            // averaged: every one weighs 1 at every pixel, at an edge as in
            // the open, where this is the tent n − |k| (the box over the n
            // residues convolved with itself). Every weight is positive: the
            // result lies within its inputs' range. As weights per tap: the
            // pixel m behind weighs (n − m)/n where the one n − m ahead is on
            // the surface, else 1; alike ahead. (b, f ≤ n − 1: the radius.)
            [[unroll]] for (int m = 1; m <= REACH; ++m) {
                float ramp = float(n - m) * inv_n;
                float behind_weight = m <= b ? (n - m <= f ? ramp : 1.0) : 0.0;
                float ahead_weight = m <= f ? (n - m <= b ? ramp : 1.0) : 0.0;
                sum += behind_weight * window[REACH - m] + ahead_weight * window[REACH + m];
            }
            total += float(min(n - 1, b + f));
        } else {
            // The Gaussian (the thesis'): its weights, normalised by those kept.
            [[unroll]] for (int m = 1; m <= REACH; ++m) {
                float w = exp(float(m * m) * falloff);
                float behind_weight = m <= b ? w : 0.0, ahead_weight = m <= f ? w : 0.0;
                sum += behind_weight * window[REACH - m] + ahead_weight * window[REACH + m];
                total += behind_weight + ahead_weight;
            }
        }
        float alpha = horizontal ? float(mask_first_bit(below) << 1) : 1.0;
        if (line >= 0) imageStore(target, horizontal ? ivec2(c, line) : ivec2(line, c), vec4(sum / total, alpha));
    }
}

#version 460
// Test probe (tests/groundtruth.rs): the ground truth's sample keys of every
// pixel of a W×H image for sample k. input: [width, height, k, seed];
// output: one key per pixel, row by row. Each invocation writes 16 pixels,
// so that a 4K image needs fewer than 65,536 groups.
#include "random.glsl"

layout(local_size_x = 64) in;
layout(set = 1, binding = 0) readonly buffer Input { uint input_words[]; };
layout(set = 1, binding = 1) writeonly buffer Output { uint keys[]; };

void main() {
    uint width = input_words[0], height = input_words[1], k = input_words[2], seed = input_words[3];
    for (uint j = 0u; j < 16u; ++j) {
        uint i = gl_GlobalInvocationID.x * 16u + j;
        if (i >= width * height) return;
        keys[i] = sample_key(uvec2(i % width, i / width), width, k, seed);
    }
}

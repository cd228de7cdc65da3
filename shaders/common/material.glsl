// What the passes that draw the scene share about its materials.
#ifndef MATERIAL_GLSL
#define MATERIAL_GLSL

// Whether a fragment of an alpha-masked material (cutoff >= 0; -1: opaque)
// is cut: its alpha, factor × vertex colour (`alpha`) × the texture's, is
// below the cutoff. The texture's alpha is read at level 0: a mip level
// averages coverage away (distant foliage thins out, and light leaks through
// a shadow map that sees it from afar), where level 0 samples the coverage
// the file draws, as the ground truth's rays do (shaders/common/bvh.glsl).
bool alpha_cut(float alpha, float cutoff, sampler2D base_color_texture, vec2 uv) {
    return cutoff >= 0.0 && alpha * textureLod(base_color_texture, uv, 0.0).a < cutoff;
}

#endif

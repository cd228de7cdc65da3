//! Every struct shared between Rust and GLSL has the layout the shader
//! compiler gave its block: member offsets read from the SPIR-V.
use std::mem::{offset_of, size_of};
use vplab::gpu_types::{
    BlurPush, DisplayPush, ExhaustivePush, FrameUniforms, GpuLight, GpuLightLayer, HierarchyPush, IsmPush, MaterialPush, RsmPush,
    SelectPush, ShadowPush, SubsetPush, UpsamplePush,
};
use vplab::vk::pipeline::spirv;
use vplab::vk::reflect::member_offsets;

fn offsets(shader: &str, block: &str) -> Vec<u32> {
    member_offsets(&spirv(shader).unwrap(), block).unwrap_or_else(|| panic!("{shader} has no block {block}"))
}

#[test]
fn frame_uniforms_match_every_shader_that_reads_them() {
    let rust = vec![
        offset_of!(FrameUniforms, view_proj),
        offset_of!(FrameUniforms, camera_position),
        offset_of!(FrameUniforms, exposure),
        offset_of!(FrameUniforms, output_size),
        offset_of!(FrameUniforms, indirect_size),
        offset_of!(FrameUniforms, light_map_size),
        offset_of!(FrameUniforms, light_layers),
        offset_of!(FrameUniforms, light_count),
        offset_of!(FrameUniforms, shadow_normal_offset),
        offset_of!(FrameUniforms, direct_min_distance),
        offset_of!(FrameUniforms, scene_diagonal),
        offset_of!(FrameUniforms, rsm_flux_unit),
        offset_of!(FrameUniforms, vpl_disc_scale),
        offset_of!(FrameUniforms, vpl_min_distance2),
        offset_of!(FrameUniforms, vpl_count),
        offset_of!(FrameUniforms, trace_every_light),
        offset_of!(FrameUniforms, gather_paper_weights),
        offset_of!(FrameUniforms, upsample_estimator),
        offset_of!(FrameUniforms, same_surface_normal_cos),
        offset_of!(FrameUniforms, same_surface_plane_tolerance),
        offset_of!(FrameUniforms, splat_threshold),
        offset_of!(FrameUniforms, scene_area),
        offset_of!(FrameUniforms, vpl_texel_disc),
        offset_of!(FrameUniforms, splat_whole_buffer),
        offset_of!(FrameUniforms, lighting_receivers),
        offset_of!(FrameUniforms, edge_normal_cos),
        offset_of!(FrameUniforms, interleave_pattern),
        offset_of!(FrameUniforms, ism_size),
        offset_of!(FrameUniforms, ism_map_texels),
        offset_of!(FrameUniforms, ism_bias),
        offset_of!(FrameUniforms, emission_unit),
    ]
    .into_iter()
    .map(|o| o as u32)
    .collect::<Vec<_>>();
    for shader in [
        "gbuffer.vert",
        "direct.frag",
        "composite.frag",
        "rsm.vert",
        "rsm.frag",
        "gather.frag",
        "exhaustive.comp",
        "upsample.comp",
        "upsample_sii.comp",
        "upsample_interpolate.comp",
        "splat.vert",
        "splat.frag",
        "splat_depth.frag",
        "split.comp",
        "split_regions.frag",
        "merge.comp",
        "discontinuity.frag",
        "blur.comp",
        "gather.rays.frag",
        "splat.rays.frag",
        "splat.ism.frag",
        "exhaustive.rays.comp",
        "upsample.rays.comp",
        "upsample_sii.rays.comp",
        "upsample_sii.ism.comp",
        "ism.comp",
    ] {
        assert_eq!(offsets(shader, "FrameUniforms"), rust, "{shader}");
    }
    // The last member is a scalar, the last of the block's 16-byte row.
    assert_eq!(size_of::<FrameUniforms>(), *rust.last().unwrap() as usize + 4);
    assert_eq!(size_of::<FrameUniforms>() % 16, 0);
}

#[test]
fn the_lights_buffers_match_every_shader_that_reads_them() {
    let light = [
        offset_of!(GpuLight, position),
        offset_of!(GpuLight, kind),
        offset_of!(GpuLight, direction),
        offset_of!(GpuLight, cos_outer),
        offset_of!(GpuLight, color),
        offset_of!(GpuLight, cos_inner),
        offset_of!(GpuLight, first_layer),
        offset_of!(GpuLight, layers),
        offset_of!(GpuLight, texel_size),
        offset_of!(GpuLight, texel_measure),
        offset_of!(GpuLight, flux_scale),
        offset_of!(GpuLight, importance_scale),
        offset_of!(GpuLight, gather_scale),
        offset_of!(GpuLight, select_probability),
        offset_of!(GpuLight, select_cdf),
        offset_of!(GpuLight, gather_radius),
        offset_of!(GpuLight, _pad),
        offset_of!(GpuLight, _pad) + 4,
        offset_of!(GpuLight, sun_origin),
        offset_of!(GpuLight, sun_edge_u),
        offset_of!(GpuLight, sun_edge_v),
    ]
    .map(|o| o as u32)
    .to_vec();
    let layer = [offset_of!(GpuLightLayer, view_proj), offset_of!(GpuLightLayer, axis), offset_of!(GpuLightLayer, light)]
        .map(|o| o as u32)
        .to_vec();
    for shader in ["direct.frag", "rsm.frag", "gather.frag", "gbuffer.frag", "trace.comp", "vpl_hierarchy.comp", "upsample.comp"]
    {
        assert_eq!(offsets(shader, "Light"), light, "{shader}");
    }
    for shader in ["direct.frag", "rsm.vert", "rsm.frag", "shadow.vert", "gather.frag", "vpl_hierarchy.comp"] {
        assert_eq!(offsets(shader, "LightLayer"), layer, "{shader}");
    }
    // std430 arrays of them: each a whole number of 16-byte rows.
    assert_eq!(size_of::<GpuLight>(), 144);
    assert_eq!(size_of::<GpuLightLayer>(), 80);
}

#[test]
fn push_constants_match() {
    let material = vec![
        offset_of!(MaterialPush, base_color) as u32,
        offset_of!(MaterialPush, emissive) as u32,
        offset_of!(MaterialPush, alpha_cutoff) as u32,
    ];
    assert_eq!(offsets("gbuffer.frag", "MaterialPush"), material);
    assert_eq!(size_of::<MaterialPush>(), 48);
    assert_eq!(offsets("shadow.vert", "ShadowPush"), vec![offset_of!(ShadowPush, layer) as u32]);
    assert_eq!(size_of::<ShadowPush>(), 4);
    let rsm =
        vec![offset_of!(RsmPush, base_color) as u32, offset_of!(RsmPush, layer) as u32, offset_of!(RsmPush, alpha_cutoff) as u32];
    assert_eq!(offsets("rsm.vert", "RsmPush"), rsm);
    assert_eq!(offsets("rsm.frag", "RsmPush"), rsm);
    assert_eq!(offsets("shadow_masked.frag", "RsmPush"), rsm);
    assert_eq!(size_of::<RsmPush>(), 32);
    let exhaustive = [
        offset_of!(ExhaustivePush, layer),
        offset_of!(ExhaustivePush, row_begin),
        offset_of!(ExhaustivePush, row_end),
        offset_of!(ExhaustivePush, accumulate),
    ];
    assert_eq!(offsets("exhaustive.comp", "ExhaustivePush"), exhaustive.map(|o| o as u32).to_vec());
    assert_eq!(size_of::<ExhaustivePush>(), 16);
    let ism = [
        offset_of!(IsmPush, points),
        offset_of!(IsmPush, points_per_vpl),
        offset_of!(IsmPush, first_vpl),
        offset_of!(IsmPush, _pad),
    ];
    assert_eq!(offsets("ism.comp", "IsmPush"), ism.map(|o| o as u32).to_vec());
    assert_eq!(size_of::<IsmPush>(), 16);
    let upsample_push = vec![
        offset_of!(UpsamplePush, slot) as u32,
        offset_of!(UpsamplePush, layer) as u32,
        offset_of!(UpsamplePush, row_begin) as u32,
        offset_of!(UpsamplePush, row_end) as u32,
        offset_of!(UpsamplePush, band) as u32,
        offset_of!(UpsamplePush, _pad) as u32,
        offset_of!(UpsamplePush, _pad) as u32 + 4,
        offset_of!(UpsamplePush, _pad) as u32 + 8,
    ];
    assert_eq!(offsets("upsample.comp", "UpsamplePush"), upsample_push);
    assert_eq!(offsets("upsample_sii.comp", "UpsamplePush"), upsample_push);
    assert_eq!(offsets("upsample_interpolate.comp", "UpsamplePush"), upsample_push);
    let hierarchy = [offset_of!(HierarchyPush, atlas), offset_of!(HierarchyPush, layer_height), offset_of!(HierarchyPush, level)];
    assert_eq!(offsets("vpl_hierarchy.comp", "HierarchyPush"), hierarchy.map(|o| o as u32).to_vec());
    assert_eq!(size_of::<HierarchyPush>(), 16);
    let select = [
        offset_of!(SelectPush, atlas),
        offset_of!(SelectPush, count),
        offset_of!(SelectPush, top),
        offset_of!(SelectPush, importance),
        offset_of!(SelectPush, half_positions),
        offset_of!(SelectPush, _pad),
    ];
    assert_eq!(offsets("vpl_select.comp", "SelectPush"), select.map(|o| o as u32).to_vec());
    assert_eq!(size_of::<SelectPush>(), 32);
    let subset = [
        offset_of!(SubsetPush, first),
        offset_of!(SubsetPush, count),
        offset_of!(SubsetPush, scale),
        offset_of!(SubsetPush, _pad),
        offset_of!(SubsetPush, tile),
    ];
    assert_eq!(offsets("gather.frag", "SubsetPush"), subset.map(|o| o as u32).to_vec());
    assert_eq!(offsets("splat.vert", "SubsetPush"), subset.map(|o| o as u32).to_vec());
    assert_eq!(size_of::<SubsetPush>(), 32);
    let blur = [
        offset_of!(BlurPush, step),
        offset_of!(BlurPush, radius),
        offset_of!(BlurPush, sigma),
        offset_of!(BlurPush, box_weights),
        offset_of!(BlurPush, box_size),
        offset_of!(BlurPush, source_split),
        offset_of!(BlurPush, _pad),
    ];
    assert_eq!(offsets("blur.comp", "BlurPush"), blur.map(|o| o as u32).to_vec());
    assert_eq!(size_of::<BlurPush>(), 32);
    let display = [
        offset_of!(DisplayPush, bounds_min),
        offset_of!(DisplayPush, bounds_max),
        offset_of!(DisplayPush, mode),
        offset_of!(DisplayPush, scale),
        offset_of!(DisplayPush, overlay),
    ];
    assert_eq!(offsets("display.frag", "DisplayPush"), display.map(|o| o as u32).to_vec());
    assert_eq!(size_of::<DisplayPush>(), 80);
}

#[test]
fn trace_materials_match_the_ground_truth_shaders() {
    use vplab::trace::TraceMaterial;
    let rust = [
        offset_of!(TraceMaterial, base_color_factor),
        offset_of!(TraceMaterial, texel_offset),
        offset_of!(TraceMaterial, width),
        offset_of!(TraceMaterial, height),
        offset_of!(TraceMaterial, sampler_bits),
        offset_of!(TraceMaterial, alpha_cutoff),
        offset_of!(TraceMaterial, emissive_texel_offset),
        offset_of!(TraceMaterial, emissive_width),
        offset_of!(TraceMaterial, emissive_height),
        offset_of!(TraceMaterial, emissive),
        offset_of!(TraceMaterial, emissive_sides),
    ]
    .map(|o| o as u32)
    .to_vec();
    for shader in ["trace.comp", "bvh_probe.comp"] {
        assert_eq!(offsets(shader, "TraceMaterial"), rust, "{shader}");
    }
    // std430 rounds the array stride up to the vec4's 16 bytes.
    assert_eq!(size_of::<TraceMaterial>(), 64);
}

#[test]
fn display_modes_match_the_shader() {
    // The GLSL constants, read from the source the build compiled.
    let source = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/shaders/display.frag")).unwrap();
    use vplab::gpu_types::*;
    for (name, value) in [
        ("DISPLAY_COLOR", DISPLAY_COLOR),
        ("DISPLAY_POSITION", DISPLAY_POSITION),
        ("DISPLAY_NORMAL", DISPLAY_NORMAL),
        ("DISPLAY_IRRADIANCE", DISPLAY_IRRADIANCE),
        ("DISPLAY_EDGES", DISPLAY_EDGES),
        ("DISPLAY_FLUX", DISPLAY_FLUX),
    ] {
        assert!(source.contains(&format!("const uint {name} = {value};")), "{name} = {value} is not in display.frag");
    }
}

#[test]
fn reflection_finds_nothing_for_unknown_blocks() {
    assert_eq!(member_offsets(&spirv("gbuffer.vert").unwrap(), "NoSuchBlock"), None);
}

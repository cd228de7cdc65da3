//! baseColorTexture reaches the G-buffer: a quad textured with four sRGB
//! colours (an external PNG), times baseColorFactor, must appear in
//! albedo.exr as the linear colours, on the right quadrants. No shared scene
//! has a base-colour texture, so this is the GPU path's only check
//! (upload, mip chain by blits, sRGB decode, glTF's top-left uv origin).
mod common;
use common::{px3, render_checked};

fn srgb_to_linear(c: u8) -> f32 {
    common::srgb_to_linear(c) as f32
}

const QUADRANTS: [[u8; 3]; 4] = [[255, 0, 0], [0, 255, 0], [0, 0, 255], [128, 128, 128]]; // TL, TR, BL, BR
const FACTOR: [f32; 3] = [1.0, 0.5, 1.0];

fn write_scene(dir: &std::path::Path) -> std::path::PathBuf {
    // 16x16 texture, four 8x8 quadrants.
    let img = image::RgbImage::from_fn(16, 16, |x, y| image::Rgb(QUADRANTS[(x / 8 + 2 * (y / 8)) as usize]));
    img.save(dir.join("quadrants.png")).unwrap();
    common::gltf_files::write_textured_quad(dir, "quadrants.png", FACTOR)
}

#[test]
fn base_color_texture_times_factor_lands_in_the_albedo_buffer() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_scene(dir.path());
    let run = render_checked(&[
        "--scene",
        path.to_str().unwrap(),
        "--size",
        "200x200",
        "--frames",
        "1",
        "--warmup",
        "0",
        "--camera",
        "0.5,0.5,2:0.5,0.5,0:30",
        "--sun",
        "0,0,-1:1",
    ]);
    let o = &run.outputs;
    let mut checked = [0usize; 4];
    for i in 0..(o.width * o.height) as usize {
        if o.normal[3 * i + 2] < 0.5 {
            continue;
        }
        let p = px3(&o.position, i);
        let (u, v) = (p[0], 1.0 - p[1]);
        // Stay clear of the quadrant borders, where filtering mixes colours.
        if [u, v].iter().any(|&t| !(0.05..=0.95).contains(&t) || (t - 0.5).abs() < 0.08) {
            continue;
        }
        let q = (u >= 0.5) as usize + 2 * (v >= 0.5) as usize;
        let expected: Vec<f32> = (0..3).map(|c| srgb_to_linear(QUADRANTS[q][c]) * FACTOR[c]).collect();
        let got = px3(&o.albedo, i);
        for c in 0..3 {
            // albedo is stored in 8 bits: half a step of rounding, plus one of filtering.
            assert!(
                (got[c] - expected[c]).abs() <= 1.5 / 255.0,
                "pixel {i} (uv {u:.2},{v:.2}): albedo {got:?}, expected {expected:?}"
            );
        }
        // Facing the sun: direct irradiance 1.
        assert!((px3(&o.direct, i)[0] - 1.0).abs() < 1e-3);
        checked[q] += 1;
    }
    assert!(checked.iter().all(|&n| n > 500), "pixels checked per quadrant: {checked:?}");
}

/// Issue 19: a texture larger than the device's largest 2D image is
/// downscaled (aspect kept) with a note, instead of an invalid image.
#[test]
fn textures_beyond_the_device_limit_are_downscaled_with_a_note() {
    assert!(vplab::gpu_scene::fit_texture(4, 2, &[0; 32], 4).is_none());
    let (w, h, px) = vplab::gpu_scene::fit_texture(8, 2, &[255; 64], 4).unwrap();
    assert_eq!((w, h, px.len()), (4, 1, 16));
    assert!(px.iter().all(|&v| v == 255), "a constant image stays constant");
    let gpu = common::validated_gpu();
    let max = gpu.limits.max_image_dimension2_d;
    let mut scene = vplab::scene::builtin::corner();
    scene.textures.push(vplab::scene::Texture {
        name: "wide".into(),
        width: max + 1,
        height: 2,
        rgba8: vec![128; (max as usize + 1) * 8],
    });
    scene.materials[0].base_color_texture = Some(0);
    let before = gpu.validation_errors();
    let gs = vplab::gpu_scene::GpuScene::new(&gpu, &scene).unwrap();
    let expected =
        format!("texture[0] wide is {}x2, larger than the device's largest 2D image ({max}); downscaled to {max}x2", max + 1);
    assert_eq!(gs.notes, vec![expected]);
    assert_eq!(gs.textures[0].desc.width, max);
    drop(gs);
    assert_eq!(gpu.validation_errors(), before, "validation errors");
}

//! The glTF features that change a surface's albedo (issue 19):
//! KHR_texture_transform and its texCoord, sampler wrap and filter modes and
//! COLOR_0. The loader is checked against the files' numbers; the G-buffer
//! (Vulkan's samplers) and the ground truth's rays (shaders/common/bvh.glsl,
//! sampling by hand) are each checked against a reference written here from
//! the glTF and Vulkan specifications.
mod common;
use common::gltf_files::{load_ok, must_fail, one_mesh, Builder, TRI};
use common::srgb_to_linear;
use glam::{DVec2, DVec4};
use serde_json::json;
use vplab::scene::{Mipmaps, Sampler, Wrap};

/// The test texture: 4×4, texel (i, j) (column, row) sRGB-encoded
/// (30 + 60i, 30 + 60j, 220 - 50i), opaque.
const TEXTURE_SIZE: i32 = 4;

fn texel_srgb(i: i32, j: i32) -> [u8; 4] {
    [(30 + 60 * i) as u8, (30 + 60 * j) as u8, (220 - 50 * i) as u8, 255]
}

fn write_texture(dir: &std::path::Path) {
    let size = TEXTURE_SIZE as u32;
    let img = image::RgbaImage::from_fn(size, size, |x, y| image::Rgba(texel_srgb(x as i32, y as i32)));
    img.save(dir.join("grid.png")).unwrap();
}

/// The transform of the GPU tests: KHR_texture_transform's offset,
/// rotation, scale, and the map u' = T·R·S·u it defines (glTF's
/// extension text, with R = [[cos, sin], [-sin, cos]]).
const OFFSET: [f32; 2] = [-0.5, -0.4];
const ROTATION: f32 = 0.3;
const SCALE: [f32; 2] = [2.2, 1.8];

fn transformed(uv: DVec2) -> DVec2 {
    let (s, c) = (ROTATION as f64).sin_cos();
    let (sx, sy) = (SCALE[0] as f64, SCALE[1] as f64);
    DVec2::new(c * sx * uv.x + s * sy * uv.y + OFFSET[0] as f64, -s * sx * uv.x + c * sy * uv.y + OFFSET[1] as f64)
}

/// Texel index `i` of `n` under Vulkan's clamp to edge and mirrored repeat
/// (the specification's `(size − 1) − mirror((i mod 2·size) − size)`).
fn clamp_to_edge(i: i32, n: i32) -> i32 {
    i.clamp(0, n - 1)
}

fn mirrored_repeat(i: i32, n: i32) -> i32 {
    let mirror = |a: i32| if a >= 0 { a } else { -(1 + a) };
    (n - 1) - mirror(i.rem_euclid(2 * n) - n)
}

/// glTF's wrap modes, by their GL enums.
const REPEAT: u32 = 10497;
const CLAMP: u32 = 33071;
const MIRROR: u32 = 33648;

/// The wrapS and wrapT of the quad's sampler in each GPU test: every mode on
/// both sides of [0, 1] (the transform maps the quad to s in [-0.5, 2.1] and
/// t in [-1.05, 1.3]).
const WRAPS: [[u32; 2]; 2] = [[CLAMP, MIRROR], [REPEAT, REPEAT]];

fn wrap(i: i32, n: i32, mode: u32) -> i32 {
    match mode {
        CLAMP => clamp_to_edge(i, n),
        MIRROR => mirrored_repeat(i, n),
        _ => i.rem_euclid(n),
    }
}

/// The vertex colour of the quad, affine in (x, z) so that interpolation
/// over either triangle gives it exactly.
fn vertex_color(x: f64, z: f64) -> DVec4 {
    DVec4::new(0.3 + 0.6 * x, 0.9 - 0.5 * z, 0.5 + 0.2 * x + 0.2 * z, 1.0 - 0.3 * x)
}

const FACTOR: [f32; 4] = [0.9, 0.8, 1.0, 1.0];

/// The base colour at (x, z) of the quad, or None within a tenth of a
/// texel of a texel edge (where rounding may pick either neighbour).
fn expected_base_color(x: f64, z: f64, wraps: [u32; 2]) -> Option<DVec4> {
    let st = transformed(DVec2::new(x, z)) * TEXTURE_SIZE as f64;
    if (st - st.round()).abs().min_element() < 0.1 {
        return None;
    }
    let i = wrap(st.x.floor() as i32, TEXTURE_SIZE, wraps[0]);
    let j = wrap(st.y.floor() as i32, TEXTURE_SIZE, wraps[1]);
    let t = texel_srgb(i, j);
    let texel = DVec4::new(srgb_to_linear(t[0]), srgb_to_linear(t[1]), srgb_to_linear(t[2]), t[3] as f64 / 255.0);
    Some(DVec4::from(FACTOR.map(|f| f as f64)) * vertex_color(x, z) * texel)
}

/// The quad y = 0, x and z in [0, 1], facing up: TEXCOORD_0 a constant the
/// texture must not read, TEXCOORD_1 = (x, z) (the transform's texCoord),
/// COLOR_0 as unsigned-short unorm; a nearest-filtered texture wrapped in s
/// and t by `wraps`, under KHR_texture_transform (required).
fn write_quad(dir: &std::path::Path, wraps: [u32; 2]) -> std::path::PathBuf {
    write_texture(dir);
    let corners = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 0.0, 1.0]];
    let mut b = Builder::default();
    let position = b.vec3(&corners);
    let normal = b.vec3(&[[0.0, 1.0, 0.0]; 4]);
    let uv0 = b.vec2(&[[0.37, 0.37]; 4]);
    let uv1 = b.vec2(&corners.map(|p| [p[0], p[2]]));
    let colors: Vec<u8> = corners
        .iter()
        .flat_map(|p| vertex_color(p[0] as f64, p[2] as f64).to_array())
        .flat_map(|c| ((c * 65535.0).round() as u16).to_le_bytes())
        .collect();
    let view = b.view(&colors);
    let color = b.accessor(json!({"bufferView": view, "componentType": 5123, "normalized": true, "count": 4, "type": "VEC4"}));
    let indices = b.indices(&[0, 2, 1, 0, 3, 2], 5123);
    let primitive = json!({
        "attributes": {"POSITION": position, "NORMAL": normal, "TEXCOORD_0": uv0, "TEXCOORD_1": uv1, "COLOR_0": color},
        "indices": indices, "material": 0,
    });
    let mut doc = one_mesh(primitive);
    doc["extensionsUsed"] = json!(["KHR_texture_transform"]);
    doc["extensionsRequired"] = json!(["KHR_texture_transform"]);
    doc["materials"] = json!([{"pbrMetallicRoughness": {
        "baseColorFactor": FACTOR,
        "baseColorTexture": {"index": 0, "texCoord": 0, "extensions": {"KHR_texture_transform": {
            "offset": OFFSET, "rotation": ROTATION, "scale": SCALE, "texCoord": 1,
        }}},
    }, "doubleSided": true}]);
    doc["textures"] = json!([{"source": 0, "sampler": 0}]);
    doc["samplers"] = json!([{"magFilter": 9728, "minFilter": 9728, "wrapS": wraps[0], "wrapT": wraps[1]}]);
    doc["images"] = json!([{"uri": "grid.png"}]);
    b.write_gltf(dir, "quad.gltf", doc)
}

#[test]
fn the_loader_bakes_the_texture_transform_and_reads_colours_and_samplers() {
    let dir = tempfile::tempdir().unwrap();
    let scene = load_ok(&write_quad(dir.path(), [CLAMP, MIRROR]));
    assert_eq!(scene.uvs.len(), 4);
    for ((p, uv), color) in scene.positions.iter().zip(&scene.uvs).zip(&scene.colors) {
        let want = transformed(DVec2::new(p[0] as f64, p[2] as f64));
        assert!((DVec2::new(uv[0] as f64, uv[1] as f64) - want).abs().max_element() < 1e-6, "{p:?}: uv {uv:?}, want {want}");
        let c = vertex_color(p[0] as f64, p[2] as f64).to_array().map(|c| (c * 65535.0).round() as u16);
        assert_eq!(*color, c, "{p:?}");
    }
    let sampler = Sampler {
        wrap_s: Wrap::ClampToEdge,
        wrap_t: Wrap::MirroredRepeat,
        mag_nearest: true,
        min_nearest: true,
        mipmaps: Mipmaps::None,
    };
    assert_eq!(scene.materials[0].sampler, sampler);
    assert!(scene.notes.iter().all(|n| !n.contains("texture_transform") && !n.contains("COLOR_0")), "{:?}", scene.notes);
    let info = vplab::scene::info::describe("quad.gltf", &scene);
    for needle in [
        "4 vertices with COLOR_0 vertex colours",
        "(4x4, wrap clamp to edge × mirrored repeat, magnified nearest, minified nearest with no mipmaps)",
    ] {
        assert!(info.contains(needle), "info lacks '{needle}':\n{info}");
    }

    // Every glTF minFilter, and none (the default: repeat, linear, mipmaps).
    for (min, nearest, mipmaps) in [
        (Some(9728), true, Mipmaps::None),
        (Some(9729), false, Mipmaps::None),
        (Some(9984), true, Mipmaps::Nearest),
        (Some(9985), false, Mipmaps::Nearest),
        (Some(9986), true, Mipmaps::Linear),
        (Some(9987), false, Mipmaps::Linear),
        (None, false, Mipmaps::Linear),
    ] {
        let mut b = Builder::default();
        let position = b.vec3(&TRI);
        let mut doc = one_mesh(json!({"attributes": {"POSITION": position}, "material": 0}));
        doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
        doc["textures"] = json!([{"source": 0, "sampler": 0}]);
        doc["samplers"] = json!([if let Some(m) = min { json!({"minFilter": m, "wrapS": 33648}) } else { json!({}) }]);
        doc["images"] = json!([{"uri": "grid.png"}]);
        let scene = load_ok(&b.write_gltf(dir.path(), "filter.gltf", doc));
        let s = scene.materials[0].sampler;
        assert_eq!((s.min_nearest, s.mipmaps, s.mag_nearest), (nearest, mipmaps, false), "minFilter {min:?}");
        assert_eq!((s.wrap_s, s.wrap_t), (if min.is_some() { Wrap::MirroredRepeat } else { Wrap::Repeat }, Wrap::Repeat));
    }
}

/// COLOR_0 in each type glTF allows, beside a primitive without (white);
/// a scene with none stores none; the types glTF forbids are refused.
#[test]
fn vertex_colours_are_read_in_every_allowed_type() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let position = b.vec3(&TRI);
    let rgb = b.vec3(&[[0.25, 0.5, 1.0], [0.0, 0.125, 0.75], [1.0, 1.0, 0.0]]);
    let view = b.view(&[255, 0, 128, 64, 1, 2, 3, 4, 0, 0, 0, 255]);
    let unorm8 = b.accessor(json!({"bufferView": view, "componentType": 5121, "normalized": true, "count": 3, "type": "VEC4"}));
    let over = b.floats(&[[1.5f32, 0.5, -0.25, 1.0], [0.5; 4], [0.5; 4]], "VEC4");
    let mesh = |attributes: &[(&str, usize)]| {
        let mut a = json!({"POSITION": position});
        for (k, v) in attributes {
            a[*k] = json!(v);
        }
        json!({"attributes": a})
    };
    let doc = json!({
        "scene": 0, "scenes": [{"nodes": [0, 1, 2, 3]}],
        "nodes": [{"mesh": 0}, {"mesh": 1}, {"mesh": 2}, {"mesh": 3}],
        "meshes": [
            {"primitives": [mesh(&[])]},
            {"primitives": [mesh(&[("COLOR_0", rgb)])]},
            {"primitives": [mesh(&[("COLOR_0", unorm8)])]},
            {"primitives": [mesh(&[("COLOR_0", over)])]},
        ],
    });
    let scene = load_ok(&b.write_gltf(dir.path(), "colors.gltf", doc));
    assert_eq!(scene.colors.len(), 12);
    let unorm = |v: f32| (v * 65535.0).round() as u16;
    // The colourless primitive came first: white, filled in afterwards.
    assert_eq!(&scene.colors[0..3], &[[u16::MAX; 4]; 3]);
    assert_eq!(scene.colors[3], [unorm(0.25), unorm(0.5), u16::MAX, u16::MAX]);
    assert_eq!(scene.colors[4], [0, unorm(0.125), unorm(0.75), u16::MAX]);
    // 8-bit unorm v/255 is exactly v·257/65535.
    assert_eq!(scene.colors[6], [255 * 257, 0, 128 * 257, 64 * 257]);
    assert_eq!(scene.colors[7], [257, 2 * 257, 3 * 257, 4 * 257]);
    assert_eq!(scene.colors[9], [u16::MAX, unorm(0.5), 0, u16::MAX]);
    assert!(scene.notes.iter().any(|n| n.contains("2 components of COLOR_0") && n.contains("clamped")), "{:?}", scene.notes);

    let mut b = Builder::default();
    let position = b.vec3(&TRI);
    let none = load_ok(&b.write_gltf(dir.path(), "plain.gltf", one_mesh(json!({"attributes": {"POSITION": position}}))));
    assert!(none.colors.is_empty(), "a scene without COLOR_0 stores no colours");

    let view = b.view(&[255; 12]);
    let raw = b.accessor(json!({"bufferView": view, "componentType": 5121, "count": 3, "type": "VEC4"}));
    let path = b.write_gltf(dir.path(), "raw.gltf", one_mesh(json!({"attributes": {"POSITION": position, "COLOR_0": raw}})));
    must_fail(&path, "COLOR_0 of mesh 'tri') has component type U8; glTF allows floats or normalized unsigned");
    let pair = b.vec2(&[[0.5; 2]; 3]);
    let path = b.write_gltf(dir.path(), "pair.gltf", one_mesh(json!({"attributes": {"POSITION": position, "COLOR_0": pair}})));
    must_fail(&path, "COLOR_0 of mesh 'tri') has type VEC2; glTF allows VEC3 or VEC4");
}

#[test]
fn a_texture_transform_that_overflows_the_coordinates_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut b = Builder::default();
    let position = b.vec3(&TRI);
    let uv = b.vec2(&[[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]);
    let mut doc = one_mesh(json!({"attributes": {"POSITION": position, "TEXCOORD_0": uv}, "material": 0}));
    doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
        "extensions": {"KHR_texture_transform": {"scale": [3e38, 1.0]}}}}}]);
    doc["textures"] = json!([{"source": 0}]);
    doc["images"] = json!([{"uri": "grid.png"}]);
    write_texture(dir.path());
    let path = b.write_gltf(dir.path(), "overflow.gltf", doc);
    must_fail(&path, "texture coordinate 1 of mesh 'tri' overflows once its material's KHR_texture_transform is applied");
}

/// The G-buffer's albedo (RGBA8 unorm) is the reference's at every pixel of
/// the quad away from a texel edge: the transform, the texture's own set,
/// both wrap modes, nearest filtering and the vertex colours.
#[test]
fn the_gbuffer_albedo_follows_the_transform_the_sampler_and_the_vertex_colours() {
    let dir = tempfile::tempdir().unwrap();
    for wraps in WRAPS {
        let o = common::render_top_down(&write_quad(dir.path(), wraps), "128x128", 22).outputs;
        let (mut checked, mut outside_s, mut outside_t, mut worst) = (0, 0, 0, 0.0f64);
        for i in 0..(o.width * o.height) as usize {
            let p = common::px3(&o.position, i);
            let n = common::px3(&o.normal, i);
            if n == [0.0; 3] || !(0.0..=1.0).contains(&p[0]) || !(0.0..=1.0).contains(&p[2]) {
                continue;
            }
            let (x, z) = (p[0] as f64, p[2] as f64);
            let Some(want) = expected_base_color(x, z, wraps) else { continue };
            let got = common::px3(&o.albedo, i);
            let err = (0..3).map(|c| (got[c] as f64 - want[c].clamp(0.0, 1.0)).abs()).fold(0.0, f64::max);
            worst = worst.max(err);
            assert!(err < 3.0 / 255.0, "wraps {wraps:?}: pixel {i} at ({x:.4}, {z:.4}): albedo {got:?}, want {want}");
            let st = transformed(DVec2::new(x, z));
            outside_s += !(0.0..=1.0).contains(&st.x) as usize;
            outside_t += !(0.0..=1.0).contains(&st.y) as usize;
            checked += 1;
        }
        assert!(
            checked > 5000 && outside_s > 1000 && outside_t > 1000,
            "{checked} pixels, {outside_s} wrapped in s, {outside_t} in t"
        );
        eprintln!("wraps {wraps:?}: {checked} pixels; largest albedo error {worst:.5}");
    }
}

/// The ground truth's rays see the same base colour as the reference
/// (factor × level-0 texel × vertex colour, RGBA), to the float rounding of
/// the sRGB decode and the 16-bit colours.
#[test]
fn the_ground_truths_rays_see_the_same_base_colour() {
    let dir = tempfile::tempdir().unwrap();
    let gpu = common::validated_gpu();
    for wraps in WRAPS {
        let scene = vplab::scene::gltf::load(&write_quad(dir.path(), wraps)).unwrap();
        let traced = vplab::trace::TraceScene::new(&gpu, &scene).unwrap();
        let n = 96;
        let points: Vec<(f64, f64)> =
            (0..n * n).map(|k| ((k % n) as f64 + 0.5, (k / n) as f64 + 0.5)).map(|(a, b)| (a / n as f64, b / n as f64)).collect();
        let rays: Vec<_> =
            points.iter().map(|&(x, z)| (glam::Vec3::new(x as f32, 1.0, z as f32), glam::Vec3::new(0.0, -1.0, 0.0))).collect();
        let hits = vplab::trace::probe(&gpu, &traced, &rays).unwrap();
        let mut checked = 0;
        for (&(x, z), hit) in points.iter().zip(&hits) {
            let hit = hit.unwrap_or_else(|| panic!("the ray at ({x}, {z}) missed the quad"));
            assert!((hit.t - 1.0).abs() < 1e-5, "t {}", hit.t);
            let Some(want) = expected_base_color(x, z, wraps) else { continue };
            let got = DVec4::from(hit.base_color.map(|c| c as f64));
            assert!((got - want).abs().max_element() < 1e-4, "wraps {wraps:?}: ({x:.4}, {z:.4}): base colour {got}, want {want}");
            checked += 1;
        }
        assert!(checked > 4000, "{checked} rays checked");
    }
    assert_eq!(gpu.validation_errors(), 0);
}

/// Texture coordinates of 1e38 are finite, so the loader keeps them, but
/// times the texture's size they are infinite: the rays' wrap must still
/// read inside the texture (a NaN remainder would index anywhere), and the
/// G-buffer and the rays give a finite colour of the texture's.
#[test]
fn huge_texture_coordinates_stay_inside_the_texture() {
    let dir = tempfile::tempdir().unwrap();
    write_texture(dir.path());
    let corners = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 1.0], [0.0, 0.0, 1.0]];
    let mut b = Builder::default();
    let position = b.vec3(&corners);
    let uv = b.vec2(&corners.map(|p| [p[0], p[2]]));
    let indices = b.indices(&[0, 2, 1, 0, 3, 2], 5123);
    let mut doc = one_mesh(json!({"attributes": {"POSITION": position, "TEXCOORD_0": uv}, "indices": indices, "material": 0}));
    doc["extensionsUsed"] = json!(["KHR_texture_transform"]);
    doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
        "extensions": {"KHR_texture_transform": {"scale": [1e38, 1e38], "offset": [-1e38, 0.0]}}}}}]);
    doc["textures"] = json!([{"source": 0}]);
    doc["images"] = json!([{"uri": "grid.png"}]);
    let path = b.write_gltf(dir.path(), "huge.gltf", doc);
    let scene = load_ok(&path);
    assert!(scene.uvs.iter().flatten().any(|c| c.abs() > 1e37), "{:?}", scene.uvs);
    let o = common::render_top_down(&path, "32x32", 22).outputs;
    assert!(o.albedo.iter().all(|c| (0.0..=1.0).contains(c)));
    let gpu = common::validated_gpu();
    let traced = vplab::trace::TraceScene::new(&gpu, &scene).unwrap();
    let rays: Vec<_> = (0..64)
        .map(|k| (glam::Vec3::new((k % 8) as f32 / 8.0 + 0.06, 1.0, (k / 8) as f32 / 8.0 + 0.06), glam::Vec3::NEG_Y))
        .collect();
    let texels: Vec<[f64; 3]> =
        (0..16).map(|k| texel_srgb(k % 4, k / 4)).map(|t| [0, 1, 2].map(|c| srgb_to_linear(t[c]))).collect();
    for hit in vplab::trace::probe(&gpu, &traced, &rays).unwrap() {
        let c = hit.expect("every ray meets the quad").base_color;
        let rgb = [0, 1, 2].map(|i| c[i] as f64);
        assert!(
            texels.iter().any(|t| (0..3).all(|i| (t[i] - rgb[i]).abs() < 1e-3)),
            "the rays' colour {c:?} is not a texel's (a read outside the texture?)"
        );
    }
    assert_eq!(gpu.validation_errors(), 0);
}

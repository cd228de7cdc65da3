//! Every third-party scene in ../shared/scenes renders validation-clean with
//! finite outputs, framed automatically (none has a camera) and lit by its
//! own light or the stated default sun.
mod common;
use common::{render_checked, shared_scene};

fn check(rel: &str) {
    let path = shared_scene(rel);
    let run = render_checked(&["--scene", &path, "--size", "160x96", "--frames", "1", "--warmup", "0", "--shadow-size", "512"]);
    let o = &run.outputs;
    let pixels = (o.width * o.height) as usize;
    let covered = (0..pixels).filter(|&i| o.normal[3 * i..3 * i + 3] != [0.0; 3]).count();
    // The automatic framing puts the scene in view.
    assert!(covered * 10 > pixels, "{rel}: only {covered} of {pixels} pixels show geometry");
    // Normals are unit length where there is geometry, zero elsewhere.
    for i in 0..pixels {
        let n = &o.normal[3 * i..3 * i + 3];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        assert!(len == 0.0 || (len - 1.0).abs() < 2e-3, "{rel}: pixel {i} normal length {len}");
    }
    let lit = (0..pixels).filter(|&i| o.direct[3 * i] > 0.0).count();
    assert!(lit > 0, "{rel}: no pixel receives direct light");
}

#[test]
fn bevy_cornell_box() {
    check("bevy_cornell_box/CornellBox.glb");
}
#[test]
fn bevy_color_floor() {
    check("bevy_color_floor/IrradianceVolumeExample.glb");
}
#[test]
fn bevy_fog_room() {
    check("bevy_fog_room/VolumetricFogExample.glb");
}
#[test]
fn godot_living_room() {
    check("godot_living_room/living_room.glb");
}
#[test]
fn godot_occlusion_room() {
    check("godot_occlusion_room/room.glb");
}
#[test]
fn godot_zdm2() {
    check("godot_zdm2/zdm2.glb");
}
#[test]
fn vk_sample_building() {
    check("vk_sample_building/subpass_scene_opaque.gltf");
}

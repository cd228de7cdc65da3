mod common;
use common::{dvec, px3, render_checked_with, segment_hits};
use glam::{DVec3, Vec3};
#[test]
fn probe() {
    let a = std::fs::read_to_string("/tmp/rc/far.args").unwrap();
    let mut args: Vec<String> = vec!["--scene".into(), "/tmp/rc/far.gltf".into()];
    args.extend(a.split_whitespace().map(String::from));
    for s in [
        "--technique",
        "exhaustive",
        "--size",
        "64x48",
        "--indirect-size",
        "64x48",
        "--rsm-size",
        "64x64",
        "--frames",
        "1",
        "--warmup",
        "0",
        "--vpl-visibility",
    ] {
        args.push(s.into());
    }
    let mut none_args = args.clone();
    none_args.push("none".into());
    args.push("rays".into());
    let run = render_checked_with(&args.iter().map(String::as_str).collect::<Vec<_>>(), true);
    let none = render_checked_with(&none_args.iter().map(String::as_str).collect::<Vec<_>>(), true);
    let scene = vplab::scene::Scene::load("/tmp/rc/far.gltf").unwrap();
    let tris: Vec<[Vec3; 3]> =
        scene.indices.chunks(3).map(|t| [0, 1, 2].map(|j| Vec3::from(scene.positions[t[j] as usize]))).collect();
    let o = &run.outputs;
    let rsm = run.rsm.as_ref().unwrap();
    let p = &run.parameters["indirect"];
    let (k, d_min) = (p["vpl_disc_scale_k"].as_f64().unwrap(), p["vpl_min_distance_m"].as_f64().unwrap());
    let i = 29 * 64 + 31;
    let (x, n) = (dvec(px3(&o.position, i)), dvec(px3(&o.normal, i)).normalize());
    eprintln!("pixel {:?} n {:?}: rays {:?} none {:?}", x, n, px3(&o.indirect, i), px3(&none.outputs.indirect, i));
    let mut lost = DVec3::ZERO;
    let mut total = DVec3::ZERO;
    let mut shown = 0;
    for ((pos, np), flux) in rsm.position.iter().zip(&rsm.normal).zip(&rsm.flux) {
        let e = common::vpl_irradiance_f64(x, n, (*pos, *np, *flux), k, d_min);
        if e == DVec3::ZERO {
            continue;
        }
        total += e;
        let from = (x + n * 2e-4).as_vec3();
        let to = (dvec([pos[0], pos[1], pos[2]]) + dvec(*np).normalize() * 2e-4).as_vec3();
        let hit: Vec<usize> =
            tris.iter().enumerate().filter(|(_, t)| segment_hits(from, to - from, t[0], t[1], t[2])).map(|(j, _)| j).collect();
        if !hit.is_empty() {
            lost += e;
            if shown < 10 {
                shown += 1;
                eprintln!("  VPL {:?} n {:?} e {:.5}: hits {:?}", pos, np, e.x, hit);
            }
        }
    }
    eprintln!("total {:?} lost on the CPU {:?}", total, lost);
}

//! Issue 36's measurements (a benchmark, not a test): imperfect shadow maps
//! against the one-bounce sum with visibility as VPLs grow, and the ground
//! truth of the placed analytic corner. Prints markdown tables.
//!
//!     cargo run --release --example visibility_goals -- ism      # the ISM table
//!     cargo run --release --example visibility_goals -- corner   # the placed corners
//!     … ism --size 160x96 --rsm-size 128x128 --vpls 1024,4096,16384 [--reference ref.bin] [-- extra render flags]
//!
//! ISM: the spot-lit Cornell box; the reference is `exhaustive
//! --vpl-visibility rays` (every RSM texel a VPL, a shadow ray each), and
//! each N renders SII with texel discs three times: without visibility,
//! with rays (SII's own sampling error) and with ISM. The error is the
//! median over pixels of |E − E_ref| / E_ref (red, green and blue summed),
//! over the pixels whose reference is above 1 % of its 99th percentile.
use vplab::cli::render_job;
use vplab::render::{render, RenderRun};
use vplab::vk::Validation;

fn run(args: &[String]) -> RenderRun {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let parsed = render_job(&args).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    let t = std::time::Instant::now();
    let r = render(&parsed, Validation::Off, true).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    eprintln!("{:>7.1} s  {}", t.elapsed().as_secs_f64(), args.join(" "));
    r
}

fn option(argv: &[String], name: &str, default: &str) -> String {
    argv.iter().position(|a| a == name).map(|i| argv[i + 1].clone()).unwrap_or_else(|| default.to_string())
}

/// Per pixel, the sum of the three channels.
fn sums(r: &RenderRun) -> Vec<f64> {
    r.outputs.indirect.chunks(3).map(|c| c.iter().map(|&v| v as f64).sum()).collect()
}

fn median_relative_error(image: &[f64], reference: &[f64]) -> f64 {
    let mut sorted: Vec<f64> = reference.to_vec();
    sorted.sort_by(f64::total_cmp);
    let floor = 0.01 * sorted[(sorted.len() * 99) / 100];
    let mut errors: Vec<f64> =
        image.iter().zip(reference).filter(|(_, &r)| r > floor).map(|(&e, &r)| (e - r).abs() / r).collect();
    errors.sort_by(f64::total_cmp);
    errors[errors.len() / 2]
}

fn ism(argv: &[String]) {
    let size = option(argv, "--size", "160x96");
    let rsm = option(argv, "--rsm-size", "128x128");
    let counts = option(argv, "--vpls", "1024,4096,16384");
    let extra: Vec<String> = argv.iter().skip_while(|a| *a != "--").skip(1).cloned().collect();
    let common: Vec<String> =
        ["--scene", "cornell", "--size", &size, "--indirect-size", &size, "--rsm-size", &rsm, "--frames", "1", "--warmup", "0"]
            .iter()
            .map(|s| s.to_string())
            .chain(extra.iter().cloned())
            .collect();
    let go = |more: &[&str]| run(&[&common[..], &more.iter().map(|s| s.to_string()).collect::<Vec<_>>()].concat());
    // `--reference FILE`: the reference's per-pixel sums, read if FILE
    // exists (from a run with the same sizes), else rendered and written.
    let cache = argv.iter().position(|a| a == "--reference").map(|i| std::path::PathBuf::from(&argv[i + 1]));
    let reference = match cache.as_ref().and_then(|f| std::fs::read(f).ok()) {
        Some(bytes) => bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect(),
        None => {
            let r = sums(&go(&["--technique", "exhaustive", "--vpl-visibility", "rays"]));
            if let Some(f) = &cache {
                std::fs::write(f, r.iter().flat_map(|v| v.to_le_bytes()).collect::<Vec<u8>>()).unwrap();
            }
            r
        }
    };
    println!("## ISM against the sum with visibility (cornell, spot, {size}, RSM {rsm}, SII texel discs {})\n", extra.join(" "));
    println!("Median relative error per pixel against `exhaustive --vpl-visibility rays`.\n");
    println!("| N | none | rays | ism | ism points | distinct per VPL | disjoint | ism ms |");
    println!("|---|---|---|---|---|---|---|---|");
    for n in counts.split(',') {
        let sii = ["--technique", "sii", "--vpls", n, "--vpl-disc-area", "texel"];
        let none = go(&sii);
        let rays = go(&[&sii[..], &["--vpl-visibility", "rays"]].concat());
        let ism = go(&[&sii[..], &["--vpl-visibility", "ism"]].concat());
        let p = &ism.parameters["visibility"]["ism"];
        println!(
            "| {n} | {:.4} | {:.4} | {:.4} | {} | {} | {} | {:.1} |",
            median_relative_error(&sums(&none), &reference),
            median_relative_error(&sums(&rays), &reference),
            median_relative_error(&sums(&ism), &reference),
            p["points"],
            p["distinct_points_per_vpl"],
            p["points_disjoint"],
            ism.timings.stage("ism").map(|s| s.ms.median).unwrap_or(f64::NAN),
        );
    }
}

/// The analytic corner's ground truth placed as tests/placement.rs places
/// it (mirrored, rotated, far away): the median relative error against the
/// exact irradiance, at `--spp` and `--size`.
fn corner(argv: &[String]) {
    use glam::{DMat3, DVec3};
    let size = option(argv, "--size", "192x192");
    let spp = option(argv, "--spp", "2048");
    let mirror = |axis: usize| {
        let mut d = DVec3::ONE;
        d[axis] = -1.0;
        DMat3::from_diagonal(d)
    };
    let deg = |a: f64| a.to_radians();
    let oblique = DVec3::new(1.0, 2.0, 3.0).normalize();
    // tests/placement.rs's placements, and the origin.
    let placements = [
        ("at the origin", DMat3::IDENTITY, DVec3::ZERO),
        ("mirrored in x", mirror(0), DVec3::ZERO),
        ("mirrored in y", mirror(1), DVec3::ZERO),
        ("mirrored in z", mirror(2), DVec3::ZERO),
        ("rotated 3° about z at x = 1e3", DMat3::from_rotation_z(deg(3.0)), DVec3::new(1e3, 0.0, 0.0)),
        ("rotated 7° about x at (1e4, 3e3, -1e4)", DMat3::from_rotation_x(deg(7.0)), DVec3::new(1e4, 3e3, -1e4)),
        ("rotated 11° about (1,2,3) at (-1e5, 5e4, 1e5)", DMat3::from_axis_angle(oblique, deg(11.0)), DVec3::new(-1e5, 5e4, 1e5)),
        ("mirrored in z, rotated 7° about z at x = 1e3", DMat3::from_rotation_z(deg(7.0)) * mirror(2), DVec3::new(1e3, 0.0, 0.0)),
    ];
    let dir = std::env::temp_dir().join(format!("vplab_corners_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    println!("## The placed corner's ground truth against its exact irradiance ({size}, {spp} spp)\n");
    println!("| placement | pixels | median relative error | mean relative error | non-finite origins |");
    println!("|---|---|---|---|---|");
    for (name, linear, offset) in placements {
        let point = |p: DVec3| linear * p + offset;
        let path = write_corner(&dir, point, linear.determinant() < 0.0, linear * DVec3::Y, linear * DVec3::X);
        let arg = |p: DVec3| {
            let w = point(p);
            format!("{},{},{}", w.x, w.y, w.z)
        };
        let camera = format!("{}:{}:60", arg(DVec3::new(1.3, 0.9, 1.5)), arg(DVec3::new(0.3, 0.3, 0.5)));
        let sun = linear * DVec3::new(-1.0, -1.0, 0.0);
        let sun = format!("{},{},{}:1", sun.x, sun.y, sun.z);
        let args: Vec<String> = [
            "--scene",
            &path,
            "--technique",
            "groundtruth",
            "--size",
            &size,
            "--spp",
            &spp,
            "--target-error",
            "0",
            "--camera",
            &camera,
            "--sun",
            &sun,
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let r = run(&args);
        let o = &r.outputs;
        let mut errors = Vec::new();
        for i in 0..(o.width * o.height) as usize {
            let v = |b: &[f32]| DVec3::new(b[3 * i] as f64, b[3 * i + 1] as f64, b[3 * i + 2] as f64);
            let n = v(&o.normal);
            if n.length() < 0.5 {
                continue;
            }
            let (x, n) = (linear.transpose() * (v(&o.position) - offset), (linear.transpose() * n).normalize());
            // Both quads are 0.8 (the writer's albedo), the sun 1 along (−1, −1, 0).
            let e_sun = 0.8 / 2f64.sqrt();
            let exact = if (n - DVec3::X).length() < 1e-2 && x.y > 0.03 {
                e_sun * form_factor(x, DVec3::X, &FLOOR)
            } else if (n - DVec3::Y).length() < 1e-2 && x.x > 0.03 {
                e_sun * form_factor(x, DVec3::Y, &WALL)
            } else {
                continue;
            };
            errors.push(o.indirect[3 * i] as f64 / exact - 1.0);
        }
        let mean = errors.iter().sum::<f64>() / errors.len() as f64;
        let mut abs: Vec<f64> = errors.iter().map(|e| e.abs()).collect();
        abs.sort_by(f64::total_cmp);
        println!(
            "| {name} | {} | {:.4} | {:+.4} | {} |",
            errors.len(),
            abs[abs.len() / 2],
            mean,
            r.parameters["groundtruth"]["non_finite_ray_origins"]
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

const FLOOR: [glam::DVec3; 4] = [
    glam::DVec3::new(0.0, 0.0, 0.0),
    glam::DVec3::new(1.0, 0.0, 0.0),
    glam::DVec3::new(1.0, 0.0, 1.0),
    glam::DVec3::new(0.0, 0.0, 1.0),
];
const WALL: [glam::DVec3; 4] = [
    glam::DVec3::new(0.0, 0.0, 0.0),
    glam::DVec3::new(0.0, 1.0, 0.0),
    glam::DVec3::new(0.0, 1.0, 1.0),
    glam::DVec3::new(0.0, 0.0, 1.0),
];

/// Point-to-polygon form factor by Lambert's contour integral.
fn form_factor(x: glam::DVec3, n: glam::DVec3, polygon: &[glam::DVec3]) -> f64 {
    let mut sum = 0.0;
    for i in 0..polygon.len() {
        let (a, b) = (polygon[i] - x, polygon[(i + 1) % polygon.len()] - x);
        let c = a.cross(b);
        if c.length() > 1e-300 {
            sum += a.angle_between(b) * n.dot(c.normalize());
        }
    }
    (sum / (2.0 * std::f64::consts::PI)).abs()
}

/// The corner's floor and wall placed by `point`, with their normals, as
/// glTF (albedo 0.8), the winding reversed where mirrored.
fn write_corner(
    dir: &std::path::Path,
    point: impl Fn(glam::DVec3) -> glam::DVec3,
    mirrored: bool,
    floor_normal: glam::DVec3,
    wall_normal: glam::DVec3,
) -> String {
    let quads = [([FLOOR[0], FLOOR[3], FLOOR[2], FLOOR[1]], floor_normal), (WALL, wall_normal)];
    let (mut positions, mut normals, mut indices) = (Vec::new(), Vec::new(), Vec::new());
    for (corners, normal) in quads {
        let base = positions.len() as u32;
        positions.extend(corners.map(|p| point(p).as_vec3().to_array()));
        normals.extend([normal.as_vec3().to_array(); 4]);
        let tri: [u32; 6] = if mirrored { [0, 2, 1, 0, 3, 2] } else { [0, 1, 2, 0, 2, 3] };
        indices.extend(tri.map(|i| base + i));
    }
    let mut bin = Vec::new();
    positions.iter().chain(&normals).flatten().for_each(|f: &f32| bin.extend(f.to_le_bytes()));
    indices.iter().for_each(|i| bin.extend(i.to_le_bytes()));
    let (lo, hi) = positions.iter().fold(([f32::MAX; 3], [f32::MIN; 3]), |(lo, hi), p| {
        (std::array::from_fn(|k| lo[k].min(p[k])), std::array::from_fn(|k| hi[k].max(p[k])))
    });
    let doc = serde_json::json!({
        "asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "scene": 0, "nodes": [{"mesh": 0}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.8, 0.8, 1.0], "metallicFactor": 0.0}}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0}]}],
        "buffers": [{"uri": "corner.bin", "byteLength": bin.len()}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 96},
            {"buffer": 0, "byteOffset": 192, "byteLength": 48}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5126, "count": 8, "type": "VEC3"},
            {"bufferView": 2, "componentType": 5125, "count": 12, "type": "SCALAR"}
        ],
    });
    std::fs::write(dir.join("corner.bin"), &bin).unwrap();
    let path = dir.join("corner.gltf");
    std::fs::write(&path, serde_json::to_vec(&doc).unwrap()).unwrap();
    path.display().to_string()
}

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    match argv.get(1).map(String::as_str) {
        Some("ism") => ism(&argv),
        Some("corner") => corner(&argv),
        _ => {
            eprintln!("usage: visibility_goals ism|corner [--size WxH] [--rsm-size WxH] [--vpls N,N,…] [--spp N]");
            std::process::exit(2);
        }
    }
}

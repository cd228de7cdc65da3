//! The median relative error and the energy ratio of one indirect.exr
//! against another (channels summed; pixels above 1 % of the reference's
//! 99th percentile): `cargo run --example exr_median -- A.exr REF.exr`.
fn sums(path: &str) -> Vec<f64> {
    let image = image::open(path).unwrap_or_else(|e| panic!("{path}: {e}")).into_rgb32f();
    image.pixels().map(|p| p.0.iter().map(|&v| v as f64).sum()).collect()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (a, r) = (sums(&args[1]), sums(&args[2]));
    let mut sorted = r.clone();
    sorted.sort_by(f64::total_cmp);
    let floor = 0.01 * sorted[sorted.len() * 99 / 100];
    let mut e: Vec<f64> = a.iter().zip(&r).filter(|(_, &r)| r > floor).map(|(x, r)| (x - r).abs() / r).collect();
    e.sort_by(f64::total_cmp);
    let energy = a.iter().sum::<f64>() / r.iter().sum::<f64>();
    println!("{}: median relative error {:.4}, energy {:.4} of {}", args[1], e[e.len() / 2], energy, args[2]);
    if std::env::var_os("EXR_WORST").is_some() {
        let w = image::open(&args[1]).unwrap().width() as usize;
        let mut idx: Vec<usize> = (0..a.len()).filter(|&i| r[i] > floor).collect();
        idx.sort_by(|&i, &j| ((a[j] - r[j]) / r[j]).abs().total_cmp(&((a[i] - r[i]) / r[i]).abs()));
        let positions = std::env::var("EXR_POSITIONS").ok().map(|p| image::open(p).unwrap().into_rgb32f());
        for &i in idx.iter().take(8) {
            let at = positions
                .as_ref()
                .map(|p| format!(" at {:?}", p.get_pixel((i % w) as u32, (i / w) as u32).0))
                .unwrap_or_default();
            println!("  pixel ({}, {}): {:.5} against {:.5}{at}", i % w, i / w, a[i], r[i]);
        }
        println!("  {} pixels off by over 1 %", idx.iter().filter(|&&i| ((a[i] - r[i]) / r[i]).abs() > 0.01).count());
    }
}

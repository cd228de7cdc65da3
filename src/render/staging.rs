//! The scene a render stages: its lights (the command line's, else the
//! file's, else a default sun), checked against what f32 outputs hold, and
//! its camera.
use crate::domain::RenderJob;
use crate::scene::emitters::{self, Emitter};
use crate::scene::{Camera, Light, Scene};
use crate::{Error, Result};

/// A scene with the lights and camera a render uses.
pub struct Staged {
    pub scene: Scene,
    /// Every light of the frame, with its name: the scene's (its name) or
    /// the command line's ("--sun 0", "--spot 1", …), or the default sun.
    pub lights: Vec<Light>,
    pub light_names: Vec<String>,
    /// "command line", "scene", "default sun", or "command line and the
    /// scene's emitters".
    pub light_source: &'static str,
    /// The scene's emissive surfaces; each stands as
    /// `settings.emitter_samples` patch lights at the end of `lights`.
    pub emitters: Vec<Emitter>,
    pub camera: Camera,
}

/// The scene with its lights and camera: the command line's lights, else
/// the file's (all, or those `--light` lists), else a stated default sun;
/// the command line's camera, else the file's first, else an automatic
/// framing.
pub fn prepare_scene(job: &RenderJob, quiet: bool) -> Result<Staged> {
    let scene = Scene::load(&job.scene)?;
    let emitters = emitters::emitters(&scene);
    let names: Vec<&str> = scene.light_names.iter().map(String::as_str).collect();
    let (lights, light_names, light_source, sources) = if !job.lights.is_empty() {
        // Numbered per flag, in the order the lights are made (suns, spots, points).
        let mut seen = [0usize; 3];
        let (names, sources): (Vec<String>, Vec<LightSource>) = job
            .lights
            .iter()
            .map(|l| {
                let (k, flag) = match l {
                    Light::Directional { .. } => (0, "--sun"),
                    Light::Spot { .. } => (1, "--spot"),
                    Light::Point { .. } => (2, "--point"),
                    Light::Patch { .. } => unreachable!("the command line makes no patch lights"),
                };
                seen[k] += 1;
                (format!("{flag} {}", seen[k] - 1), LightSource::Option(flag))
            })
            .unzip();
        (job.lights.clone(), names, "command line", sources)
    } else if scene.lights.is_empty() && emitters.is_empty() {
        if !quiet {
            eprintln!("note: scene {} has no light: using the default sun (--sun 0.3,-1,-0.4:3)", job.scene);
        }
        (
            vec![Scene::default_light()],
            vec!["default sun".to_string()],
            "default sun",
            vec![LightSource::Option("the default sun")],
        )
    } else {
        let chosen: Vec<usize> = match &job.scene_lights {
            None => (0..scene.lights.len()).collect(),
            Some(list) => {
                let mut chosen = Vec::new();
                for pick in list.split(',').map(str::trim) {
                    let i = choose("--light", "light", pick, &names, &job.scene)?;
                    if chosen.contains(&i) {
                        return Err(Error::arg("--light", format!("light {i} '{}' is listed twice", names[i])));
                    }
                    chosen.push(i);
                }
                chosen
            }
        };
        (
            chosen.iter().map(|&i| scene.lights[i]).collect(),
            chosen.iter().map(|&i| names[i].to_string()).collect(),
            "scene",
            chosen.iter().map(|&i| LightSource::Scene(i)).collect(),
        )
    };
    let camera_names: Vec<&str> = scene.cameras.iter().map(|c| c.0.as_str()).collect();
    let chosen_camera = match &job.scene_camera {
        Some(pick) => Some(scene.cameras[choose("--gltf-camera", "camera", pick, &camera_names, &job.scene)?].1),
        None => scene.camera(),
    };
    let camera = job.camera.or(chosen_camera).unwrap_or_else(|| scene.auto_camera());
    // Each emitter as its patch lights, after the punctual ones.
    let (mut lights, mut light_names, mut sources) = (lights, light_names, sources);
    let k = job.settings.emitter_samples;
    for e in &emitters {
        for (i, patch) in emitters::patch_lights(&scene, e, k).into_iter().enumerate() {
            lights.push(patch);
            light_names.push(format!("emitter '{}' {i}", e.name));
            sources.push(LightSource::Emitter(e.name.clone()));
        }
    }
    let light_source = match (light_source, emitters.is_empty()) {
        (source, true) => source,
        ("command line", false) => "command line and the scene's emitters",
        (_, false) => "scene",
    };
    check_light_range(&lights, &sources, &scene, &job.settings, &job.scene)?;
    Ok(Staged { scene, lights, light_names, light_source, emitters, camera })
}

/// The index of the scene's `what` named or numbered `pick` among `names`
/// (a name first: "2" may be a name), or an error listing them.
fn choose(flag: &str, what: &str, pick: &str, names: &[&str], scene: &str) -> Result<usize> {
    if let Some(i) = names.iter().position(|n| *n == pick) {
        return Ok(i);
    }
    if let Some(i) = pick.parse::<usize>().ok().filter(|&i| i < names.len()) {
        return Ok(i);
    }
    let listed = if names.is_empty() {
        format!("scene {scene} has no {what}s")
    } else {
        let all: Vec<String> = names.iter().enumerate().map(|(i, n)| format!("{i} '{n}'")).collect();
        format!("scene {scene} has the {what}s {}", all.join(", "))
    };
    Err(Error::arg(flag, format!("{listed}; none is '{pick}'")))
}

/// Where the light came from, for its refusal.
enum LightSource {
    Option(&'static str),
    /// The scene's light of this index.
    Scene(usize),
    /// A patch of the scene's emitter of this name.
    Emitter(String),
}

/// The most irradiance (W/m²) any output may reach in the worst case:
/// f32 holds 3.4e38, and the sums over VPLs and pixels keep a margin.
pub(crate) const MAX_IRRADIANCE: f64 = 1e30;

/// Refuses lights so strong that some output could overflow f32 (a point
/// light of 1e35 W/sr once ended in "internal error: non-finite values").
/// The bound is the worst case, whatever the geometry: the direct light at
/// its smallest distance, and every VPL's flux (at most the light's whole
/// power into the map) at the VPL kernel's smallest distance.
fn check_light_range(
    lights: &[Light],
    sources: &[LightSource],
    scene: &Scene,
    s: &crate::domain::Settings,
    spec: &str,
) -> Result<()> {
    let diagonal = scene.bounds.diagonal().max(1e-30) as f64;
    let d_direct = s.direct_min_distance as f64 * diagonal;
    let d_vpl = s.vpl_min_distance as f64 * diagonal;
    let worst_of = |light: &Light| match *light {
        Light::Directional { irradiance, .. } => {
            let e = irradiance.max_element() as f64;
            // The flux the map can hold is E_L times the scene's footprint (< diagonal²).
            (e, "irradiance (W/m²)", e.max(e * diagonal * diagonal / (std::f64::consts::PI * d_vpl * d_vpl)))
        }
        Light::Spot { intensity, .. } | Light::Point { intensity, .. } | Light::Patch { intensity, .. } => {
            let i = intensity.max_element() as f64;
            // Direct: I/d²; the VPLs carry at most 4π·I in all, each spread over π·d².
            (i, "intensity (W/sr)", (i / (d_direct * d_direct)).max(4.0 * i / (d_vpl * d_vpl)))
        }
    };
    let refuse = |source: &LightSource, msg: String| match *source {
        LightSource::Option(flag) => Error::arg(flag, msg),
        LightSource::Scene(i) => Error::scene(spec, format!("its light {i}: {msg}")),
        LightSource::Emitter(ref name) => Error::scene(spec, format!("its emitter '{name}': {msg}")),
    };
    let mut total = 0.0;
    for (light, source) in lights.iter().zip(sources) {
        let (strength, what, worst) = worst_of(light);
        if !(worst.is_finite() && worst <= MAX_IRRADIANCE) {
            return Err(refuse(
                source,
                format!(
                    "a light of {what} {strength:.3e} could make the irradiance reach {worst:.1e} W/m² at the smallest distances the estimators use \
                     (in this scene of diagonal {diagonal:.3e} m), beyond the {MAX_IRRADIANCE:e} vplab's f32 outputs hold; give a weaker light"
                ),
            ));
        }
        total += worst;
    }
    if total <= MAX_IRRADIANCE {
        return Ok(());
    }
    // Each alone fits, together they do not: name the strongest.
    let strongest =
        (0..lights.len()).max_by(|&a, &b| worst_of(&lights[a]).2.total_cmp(&worst_of(&lights[b]).2)).expect("a light");
    Err(refuse(
        &sources[strongest],
        format!(
            "the {} lights together could make the irradiance reach {total:.1e} W/m² at the smallest distances the estimators use, \
             beyond the {MAX_IRRADIANCE:e} vplab's f32 outputs hold; give weaker lights",
            lights.len()
        ),
    ))
}

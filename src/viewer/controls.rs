//! The viewer's keys and its fly camera. One table maps keys to actions:
//! the keyboard, `--press FRAME:KEY` scripts and `--help-keys` all read it.
use crate::scene::{Aabb, Camera, Light};
use glam::{Quat, Vec3};
use winit::keyboard::KeyCode;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    Direct,
    Rsm,
    Sii,
    NextPattern,
    PrevPattern,
    MoreVpls,
    FewerVpls,
    NextSplit,
    NextBuffer,
    PrevBuffer,
    NextLayer,
    LightLeft,
    LightRight,
    LightUp,
    LightDown,
    ToggleVsync,
    ToggleOverlay,
    Capture,
    Screenshot,
    AutoExpose,
    Help,
    Quit,
}

/// (name for `--press`, key, with shift, action, what it does).
pub const KEYS: &[(&str, KeyCode, bool, Action, &str)] = &[
    ("1", KeyCode::Digit1, false, Action::Direct, "technique direct"),
    ("2", KeyCode::Digit2, false, Action::Rsm, "technique rsm"),
    ("3", KeyCode::Digit3, false, Action::Sii, "technique sii"),
    ("p", KeyCode::KeyP, false, Action::NextPattern, "next interleaving pattern (1x1, 2x2, 2x4, 4x4, 8x8)"),
    ("P", KeyCode::KeyP, true, Action::PrevPattern, "previous pattern"),
    ("plus", KeyCode::Equal, false, Action::MoreVpls, "twice the VPLs"),
    ("minus", KeyCode::Minus, false, Action::FewerVpls, "half the VPLs"),
    ("m", KeyCode::KeyM, false, Action::NextSplit, "split implementation (none, direct, remap)"),
    (
        "b",
        KeyCode::KeyB,
        false,
        Action::NextBuffer,
        "show the next buffer (final, G-buffer, RSM, split, lit, before/after blur, edges, indirect)",
    ),
    ("B", KeyCode::KeyB, true, Action::PrevBuffer, "show the previous buffer"),
    ("l", KeyCode::KeyL, false, Action::NextLayer, "next layer of an RSM image (point lights have six)"),
    ("left", KeyCode::ArrowLeft, false, Action::LightLeft, "turn the light left"),
    ("right", KeyCode::ArrowRight, false, Action::LightRight, "turn the light right"),
    ("up", KeyCode::ArrowUp, false, Action::LightUp, "raise the light"),
    ("down", KeyCode::ArrowDown, false, Action::LightDown, "lower the light"),
    ("v", KeyCode::KeyV, false, Action::ToggleVsync, "vsync on/off"),
    ("o", KeyCode::KeyO, false, Action::ToggleOverlay, "timings overlay on/off"),
    ("c", KeyCode::KeyC, false, Action::Capture, "RenderDoc capture of the next frame (needs --renderdoc)"),
    ("f2", KeyCode::F2, false, Action::Screenshot, "save screenshot-N.png and screenshot-N.timings.json in --out"),
    ("x", KeyCode::KeyX, false, Action::AutoExpose, "auto exposure again"),
    ("h", KeyCode::KeyH, false, Action::Help, "print these keys"),
    ("escape", KeyCode::Escape, false, Action::Quit, "quit"),
];

pub fn action_for(key: KeyCode, shift: bool) -> Option<Action> {
    KEYS.iter().find(|k| k.1 == key && k.2 == shift).or_else(|| KEYS.iter().find(|k| k.1 == key)).map(|k| k.3)
}

pub fn action_named(name: &str) -> Option<Action> {
    KEYS.iter().find(|k| k.0 == name).or_else(|| KEYS.iter().find(|k| k.0.eq_ignore_ascii_case(name))).map(|k| k.3)
}

pub fn help() -> String {
    let mut s = String::from(
        "vplab view keys:\n  W A S D / Q E   fly forward, left, back, right / down, up (Shift: 4× faster)\n  mouse drag      look around (left or right button)\n",
    );
    for (name, _, _, _, what) in KEYS {
        s.push_str(&format!("  {name:<15} {what}\n"));
    }
    s
}

/// A camera flown by WASD/QE and turned by the mouse (yaw about world up).
pub struct FlyCamera {
    pub eye: Vec3,
    yaw: f32,
    pitch: f32,
    yfov: f32,
    /// Metres per second at normal speed: a quarter of the scene per second.
    speed: f32,
}

impl FlyCamera {
    pub fn new(camera: &Camera, bounds: &Aabb) -> FlyCamera {
        let dir = (camera.target - camera.eye).normalize_or(Vec3::NEG_Z);
        FlyCamera {
            eye: camera.eye,
            yaw: dir.x.atan2(-dir.z),
            pitch: dir.y.clamp(-1.0, 1.0).asin(),
            yfov: camera.yfov,
            speed: 0.25 * bounds.diagonal().max(1e-3),
        }
    }

    pub fn forward(&self) -> Vec3 {
        Vec3::new(self.yaw.sin() * self.pitch.cos(), self.pitch.sin(), -self.yaw.cos() * self.pitch.cos())
    }

    pub fn camera(&self) -> Camera {
        Camera { eye: self.eye, target: self.eye + self.forward(), up: Vec3::Y, yfov: self.yfov }
    }

    /// Turns by a mouse motion of (dx, dy) pixels.
    pub fn look(&mut self, dx: f64, dy: f64) {
        const RADIANS_PER_PIXEL: f32 = 0.004;
        self.yaw += dx as f32 * RADIANS_PER_PIXEL;
        self.pitch = (self.pitch - dy as f32 * RADIANS_PER_PIXEL).clamp(-1.5, 1.5);
    }

    /// Moves for `dt` seconds along the held keys' directions; true if it moved.
    pub fn fly(&mut self, held: &[KeyCode], fast: bool, dt: f32) -> bool {
        let forward = self.forward();
        let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
        let mut v = Vec3::ZERO;
        for k in held {
            v += match k {
                KeyCode::KeyW => forward,
                KeyCode::KeyS => -forward,
                KeyCode::KeyD => right,
                KeyCode::KeyA => -right,
                KeyCode::KeyE => Vec3::Y,
                KeyCode::KeyQ => -Vec3::Y,
                _ => Vec3::ZERO,
            };
        }
        if v == Vec3::ZERO {
            return false;
        }
        self.eye += v.normalize() * self.speed * if fast { 4.0 } else { 1.0 } * dt.min(0.25);
        true
    }
}

/// The light's direction (or position) for the terminal.
pub fn describe_light(light: &Light) -> String {
    let v = |v: Vec3| format!("({:.3}, {:.3}, {:.3})", v.x, v.y, v.z);
    match *light {
        Light::Directional { direction, .. } => format!("direction {}", v(direction.normalize())),
        Light::Spot { direction, .. } => format!("direction {}", v(direction.normalize())),
        Light::Point { position, .. } | Light::Patch { position, .. } => format!("position {}", v(position)),
    }
}

/// The light turned by `yaw` about world up and tilted by `pitch`: a
/// directional or spot light's direction turns; a point light moves about
/// the scene's centre.
pub fn turn_light(light: &Light, bounds: &Aabb, yaw: f32, pitch: f32) -> Light {
    let turn = |d: Vec3| -> Vec3 {
        let d = Quat::from_rotation_y(yaw) * d;
        let axis = d.cross(Vec3::Y).normalize_or(Vec3::X);
        let tilted = Quat::from_axis_angle(axis, pitch) * d;
        // Never onto the pole (straight up or down), where the light's
        // frame degenerates; moving off it, as from a spot pointing
        // straight down, is always allowed.
        let (before, after) = (d.normalize_or_zero().y.abs(), tilted.normalize_or_zero().y.abs());
        if after > 0.9995 && after >= before {
            d
        } else {
            tilted
        }
    };
    match *light {
        Light::Directional { direction, irradiance } => Light::Directional { direction: turn(direction), irradiance },
        Light::Spot { position, direction, intensity, inner_cone, outer_cone } => {
            Light::Spot { position, direction: turn(direction), intensity, inner_cone, outer_cone }
        }
        Light::Point { position, intensity } => {
            let centre = 0.5 * (bounds.min + bounds.max);
            Light::Point { position: centre + turn(position - centre), intensity }
        }
        // A point of a surface stays on it.
        Light::Patch { .. } => *light,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_name_is_unique_and_maps_back() {
        for (name, key, shift, action, _) in KEYS {
            assert_eq!(KEYS.iter().filter(|k| k.0 == *name).count(), 1, "{name}");
            assert_eq!(action_named(name), Some(*action));
            assert_eq!(action_for(*key, *shift), Some(*action), "{name}");
        }
        assert_eq!(action_named("nope"), None);
    }

    #[test]
    fn fly_camera_round_trips_a_camera_direction() {
        let bounds = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
        let cam = Camera { eye: Vec3::new(0.0, 1.0, 3.0), target: Vec3::new(1.0, 0.5, 0.0), up: Vec3::Y, yfov: 0.7 };
        let fly = FlyCamera::new(&cam, &bounds);
        let want = (cam.target - cam.eye).normalize();
        assert!(fly.forward().distance(want) < 1e-5, "{:?} vs {want:?}", fly.forward());
        let mut moved = FlyCamera::new(&cam, &bounds);
        assert!(moved.fly(&[KeyCode::KeyW], false, 0.1));
        assert!((moved.eye - cam.eye).normalize().distance(want) < 1e-5);
        assert!(!moved.fly(&[], false, 0.1));
    }

    #[test]
    fn a_light_pointing_straight_down_can_be_tilted_but_not_onto_the_pole() {
        let bounds = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
        let spot =
            Light::Spot { position: Vec3::Y, direction: Vec3::NEG_Y, intensity: Vec3::ONE, inner_cone: 0.3, outer_cone: 0.5 };
        let tilted = turn_light(&spot, &bounds, 0.0, 0.05);
        let Light::Spot { direction, .. } = tilted else { panic!("kind changed") };
        assert!((direction.normalize().y + 0.05f32.cos()).abs() < 1e-4, "{direction:?}");
        // Tilting back would land on the pole: refused, the light stays.
        assert_eq!(turn_light(&tilted, &bounds, 0.0, -0.05), tilted);
    }

    #[test]
    fn turning_keeps_the_light_kind_and_length() {
        let bounds = Aabb { min: Vec3::ZERO, max: Vec3::ONE };
        let sun = Light::Directional { direction: Vec3::new(0.3, -1.0, -0.4), irradiance: Vec3::ONE };
        let Light::Directional { direction, .. } = turn_light(&sun, &bounds, 0.3, 0.1) else { panic!("kind changed") };
        assert!((direction.length() - Vec3::new(0.3, -1.0, -0.4).length()).abs() < 1e-5);
        assert!(direction.distance(Vec3::new(0.3, -1.0, -0.4)) > 0.05);
    }
}

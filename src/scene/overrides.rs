//! Lights and cameras given on the command line (`--sun`, `--spot`,
//! `--camera`), for scenes that carry none or to override theirs.
//!
//! - `--sun DIR[:E]`: DIR = `x,y,z`, the direction the light travels
//!   (normalised); E = irradiance, a number or `r,g,b` (default 3).
//! - `--spot POS:DIR:ANGLE[:I]`: position `x,y,z`, direction `x,y,z`, ANGLE =
//!   outer cone half-angle in degrees (0 < ANGLE < 90; the inner cone is 0.8 ×
//!   the outer), I = radiant intensity, a number or `r,g,b` (default 1).
//! - `--camera EYE:TARGET[:FOV]`: FOV = vertical field of view in degrees
//!   (0 < FOV < 180, default 45); up is +Y (+Z when looking along Y).
use super::{Camera, Light};
use crate::{Error, Result};
use glam::Vec3;

const SUN_FORM: &str = "DIR[:E] (DIR = x,y,z, the direction the light travels; E = irradiance, a number or r,g,b)";
const SPOT_FORM: &str = "POS:DIR:ANGLE[:I] (POS and DIR = x,y,z; ANGLE = outer cone half-angle in degrees, 0 < ANGLE < 90; I = intensity, a number or r,g,b)";
const CAMERA_FORM: &str = "EYE:TARGET[:FOV] (EYE and TARGET = x,y,z; FOV = vertical field of view in degrees, 0 < FOV < 180)";

/// Default irradiance of `--sun` without `:E`.
pub const DEFAULT_SUN_IRRADIANCE: f32 = 3.0;
/// Default radiant intensity of `--spot` without `:I`.
pub const DEFAULT_SPOT_INTENSITY: f32 = 1.0;
/// Default vertical field of view of `--camera`, in degrees.
pub const DEFAULT_CAMERA_FOV_DEG: f32 = 45.0;
/// Inner cone of `--spot` as a fraction of its outer cone.
pub const SPOT_INNER_FRACTION: f32 = 0.8;

fn fail(arg: &str, form: &str, s: &str, why: &str) -> Error {
    Error::arg(arg, format!("expected {form}, got '{s}': {why}"))
}

/// Parses comma-separated finite numbers.
/// The ':'-separated parts of `s`, between `min` and `max` of them.
fn split_parts(s: &str, min: usize, max: usize) -> std::result::Result<Vec<&str>, String> {
    let parts: Vec<&str> = s.split(':').collect();
    if (min..=max).contains(&parts.len()) {
        Ok(parts)
    } else {
        Err(format!("{} ':'-separated parts, expected {min} to {max}", parts.len()))
    }
}

fn numbers(part: &str) -> std::result::Result<Vec<f32>, String> {
    part.split(',')
        .map(|t| {
            let t = t.trim();
            match t.parse::<f32>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(format!("'{t}' is not a finite number")),
                Err(_) => Err(format!("'{t}' is not a number")),
            }
        })
        .collect()
}

fn vec3(part: &str, what: &str) -> std::result::Result<Vec3, String> {
    let v = numbers(part)?;
    if v.len() != 3 {
        return Err(format!("{what} needs 3 numbers x,y,z, found {}", v.len()));
    }
    Ok(Vec3::new(v[0], v[1], v[2]))
}

fn direction(part: &str) -> std::result::Result<Vec3, String> {
    let d = vec3(part, "the direction")?;
    let n = d.normalize_or_zero();
    if n == Vec3::ZERO || !n.is_finite() {
        return Err("the direction must not be the zero vector".to_string());
    }
    Ok(n)
}

/// A scalar or `r,g,b`, each finite and ≥ 0.
fn colour(part: &str, what: &str) -> std::result::Result<Vec3, String> {
    let v = numbers(part)?;
    let c = match v.len() {
        1 => Vec3::splat(v[0]),
        3 => Vec3::new(v[0], v[1], v[2]),
        n => return Err(format!("{what} needs 1 number or 3 numbers r,g,b, found {n}")),
    };
    if c.min_element() < 0.0 {
        return Err(format!("{what} must not be negative"));
    }
    Ok(c)
}

/// `--sun DIR[:E]`: a directional light travelling along DIR with
/// irradiance E (default [`DEFAULT_SUN_IRRADIANCE`]).
pub fn parse_sun(s: &str) -> Result<Light> {
    let fail = |why: String| fail("--sun", SUN_FORM, s, &why);
    let parts = split_parts(s, 1, 2).map_err(fail)?;
    let direction = direction(parts[0]).map_err(fail)?;
    let irradiance = match parts.get(1) {
        Some(e) => colour(e, "the irradiance").map_err(fail)?,
        None => Vec3::splat(DEFAULT_SUN_IRRADIANCE),
    };
    Ok(Light::Directional { direction, irradiance })
}

/// `--spot POS:DIR:ANGLE[:I]`: a spot light at POS along DIR, outer cone
/// half-angle ANGLE degrees, inner cone `inner` degrees (`--spot-inner`,
/// default [`SPOT_INNER_FRACTION`] of ANGLE), and radiant intensity I
/// (default [`DEFAULT_SPOT_INTENSITY`]).
pub fn parse_spot(s: &str, inner: Option<f32>) -> Result<Light> {
    let fail = |why: String| fail("--spot", SPOT_FORM, s, &why);
    let parts = split_parts(s, 3, 4).map_err(fail)?;
    let position = vec3(parts[0], "the position").map_err(fail)?;
    let direction = direction(parts[1]).map_err(fail)?;
    let angle = numbers(parts[2]).map_err(fail)?;
    let angle = match angle[..] {
        [a] if a > 0.0 && a < 90.0 => a,
        [a] => return Err(fail(format!("the cone angle {a} must lie strictly between 0 and 90 degrees"))),
        _ => return Err(fail("the cone angle must be one number of degrees".to_string())),
    };
    let intensity = match parts.get(3) {
        Some(i) => colour(i, "the intensity").map_err(fail)?,
        None => Vec3::splat(DEFAULT_SPOT_INTENSITY),
    };
    let outer_cone = angle.to_radians();
    let inner_cone = match inner {
        None => SPOT_INNER_FRACTION * outer_cone,
        Some(i) if i <= angle => i.to_radians(),
        Some(i) => {
            return Err(Error::arg("--spot-inner", format!("{i} degrees is wider than the outer cone's {angle}")));
        }
    };
    Ok(Light::Spot { position, direction, intensity, inner_cone, outer_cone })
}

const POINT_FORM: &str = "POS[:I] (position x,y,z; intensity a scalar or r,g,b)";

/// `--point POS[:I]`: an isotropic point light of radiant intensity I
/// (default 1) replacing the scene's light.
pub fn parse_point(s: &str) -> Result<Light> {
    let fail = |why: String| fail("--point", POINT_FORM, s, &why);
    let parts = split_parts(s, 1, 2).map_err(fail)?;
    let position = vec3(parts[0], "the position").map_err(fail)?;
    let intensity = match parts.get(1) {
        Some(i) => colour(i, "the intensity").map_err(fail)?,
        None => Vec3::splat(DEFAULT_SPOT_INTENSITY),
    };
    Ok(Light::Point { position, intensity })
}

/// `--camera EYE:TARGET[:FOV]`: a perspective camera at EYE looking at
/// TARGET, with a vertical field of view of FOV degrees (default
/// [`DEFAULT_CAMERA_FOV_DEG`]); up is +Y, or +Z when looking along Y.
pub fn parse_camera(s: &str) -> Result<Camera> {
    let fail = |why: String| fail("--camera", CAMERA_FORM, s, &why);
    let parts = split_parts(s, 2, 3).map_err(fail)?;
    let eye = vec3(parts[0], "the eye").map_err(fail)?;
    let target = vec3(parts[1], "the target").map_err(fail)?;
    let view = (target - eye).normalize_or_zero();
    if view == Vec3::ZERO || !view.is_finite() {
        return Err(fail("the eye and the target must differ".to_string()));
    }
    let fov = match parts.get(2) {
        Some(f) => match numbers(f).map_err(fail)?[..] {
            [f] if f > 0.0 && f < 180.0 => f,
            [f] => return Err(fail(format!("the field of view {f} must lie strictly between 0 and 180 degrees"))),
            _ => return Err(fail("the field of view must be one number of degrees".to_string())),
        },
        None => DEFAULT_CAMERA_FOV_DEG,
    };
    let up = if view.cross(Vec3::Y).length() < 1e-4 { Vec3::Z } else { Vec3::Y };
    Ok(Camera { eye, target, up, yfov: fov.to_radians() })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b).abs().max_element() < 1e-6
    }

    fn message(e: Error) -> String {
        format!("{e}")
    }

    #[test]
    fn sun_direction_and_default_irradiance() {
        let Light::Directional { direction, irradiance } = parse_sun("0,-2,0").unwrap() else { panic!() };
        assert!(close(direction, Vec3::NEG_Y));
        assert_eq!(irradiance, Vec3::splat(3.0));
    }

    #[test]
    fn sun_scalar_and_rgb_irradiance() {
        let Light::Directional { direction, irradiance } = parse_sun("0.3,-1,-0.4:2.5").unwrap() else { panic!() };
        assert!(close(direction, Vec3::new(0.3, -1.0, -0.4).normalize()));
        assert_eq!(irradiance, Vec3::splat(2.5));
        let Light::Directional { irradiance, .. } = parse_sun(" 1, 0 ,0 : 1,2,3").unwrap() else { panic!() };
        assert_eq!(irradiance, Vec3::new(1.0, 2.0, 3.0));
    }

    #[test]
    fn sun_errors() {
        for bad in [
            "",
            "0,0,0",
            "1,2",
            "1,2,3,4",
            "a,b,c",
            "1,nan,0",
            "1,inf,0",
            "0,-1,0:",
            "0,-1,0:1,2",
            "0,-1,0:-1",
            "0,-1,0:1:2",
            "1e40,0,0",
        ] {
            let m = message(parse_sun(bad).unwrap_err());
            assert!(m.contains("--sun"), "{m}");
            assert!(m.contains(&format!("got '{bad}'")), "{m}");
            assert!(m.contains("expected DIR[:E]"), "{m}");
        }
        assert!(message(parse_sun("0,0,0").unwrap_err()).contains("zero vector"));
        assert!(message(parse_sun("1,nan,0").unwrap_err()).contains("not a finite number"));
    }

    #[test]
    fn spot_parses() {
        let Light::Spot { position, direction, intensity, inner_cone, outer_cone } = parse_spot("1,2,3:0,0,-5:30", None).unwrap()
        else {
            panic!()
        };
        assert_eq!(position, Vec3::new(1.0, 2.0, 3.0));
        assert!(close(direction, Vec3::NEG_Z));
        assert_eq!(intensity, Vec3::ONE);
        assert!((outer_cone - 30f32.to_radians()).abs() < 1e-6);
        assert!((inner_cone - 0.8 * 30f32.to_radians()).abs() < 1e-6);
        let Light::Spot { inner_cone, .. } = parse_spot("1,2,3:0,0,-5:30", Some(30.0)).unwrap() else { panic!() };
        assert!((inner_cone - 30f32.to_radians()).abs() < 1e-6, "--spot-inner sets the inner cone");
        assert!(message(parse_spot("1,2,3:0,0,-5:30", Some(31.0)).unwrap_err()).contains("--spot-inner"));
        let Light::Spot { intensity, .. } = parse_spot("0,0,0:1,0,0:45:10,20,30", None).unwrap() else { panic!() };
        assert_eq!(intensity, Vec3::new(10.0, 20.0, 30.0));
        let Light::Spot { intensity, .. } = parse_spot("0,0,0:1,0,0:45:7", None).unwrap() else { panic!() };
        assert_eq!(intensity, Vec3::splat(7.0));
    }

    #[test]
    fn spot_errors() {
        for bad in [
            "0,0,0:0,-1,0",
            "0,0,0:0,0,0:30",
            "0,0,0:0,-1,0:0",
            "0,0,0:0,-1,0:90",
            "0,0,0:0,-1,0:-5",
            "0,0,0:0,-1,0:30,40",
            "0,0,0:0,-1,0:x",
            "0,0,0:0,-1,0:30:1,2",
            "0,0,0:0,-1,0:30:1:2",
            "0,0:0,-1,0:30",
            "0,NaN,0:0,-1,0:30",
        ] {
            let m = message(parse_spot(bad, None).unwrap_err());
            assert!(m.contains("--spot"), "{m}");
            assert!(m.contains(&format!("got '{bad}'")), "{m}");
            assert!(m.contains("expected POS:DIR:ANGLE[:I]"), "{m}");
        }
        assert!(message(parse_spot("0,0,0:0,-1,0:90", None).unwrap_err()).contains("between 0 and 90"));
    }

    #[test]
    fn camera_parses() {
        let c = parse_camera("0,1,5:0,1,0").unwrap();
        assert_eq!(c.eye, Vec3::new(0.0, 1.0, 5.0));
        assert_eq!(c.target, Vec3::new(0.0, 1.0, 0.0));
        assert_eq!(c.up, Vec3::Y);
        assert!((c.yfov - 45f32.to_radians()).abs() < 1e-6);
        let c = parse_camera("0,1,5:0,1,0:60").unwrap();
        assert!((c.yfov - 60f32.to_radians()).abs() < 1e-6);
        // Looking straight down: up falls back to +Z.
        let c = parse_camera("0,10,0:0,0,0").unwrap();
        assert_eq!(c.up, Vec3::Z);
        let c = parse_camera("0,0,0:0,3,0:30").unwrap();
        assert_eq!(c.up, Vec3::Z);
    }

    #[test]
    fn camera_errors() {
        for bad in [
            "1,2,3:1,2,3",
            "1,2,3",
            "1,2,3:4,5,6:0",
            "1,2,3:4,5,6:180",
            "1,2,3:4,5,6:45:1",
            "1,2:4,5,6",
            "1,2,3:4,5,inf",
            "1,2,3:4,5,6:1,2",
            "",
        ] {
            let m = message(parse_camera(bad).unwrap_err());
            assert!(m.contains("--camera"), "{m}");
            assert!(m.contains(&format!("got '{bad}'")), "{m}");
            assert!(m.contains("expected EYE:TARGET[:FOV]"), "{m}");
        }
        assert!(message(parse_camera("1,2,3:1,2,3").unwrap_err()).contains("must differ"));
    }

    #[test]
    fn point_lights() {
        assert_eq!(parse_point("1,2,3").unwrap(), Light::Point { position: Vec3::new(1.0, 2.0, 3.0), intensity: Vec3::ONE });
        assert_eq!(parse_point("0,1,0:2,3,4").unwrap(), Light::Point { position: Vec3::Y, intensity: Vec3::new(2.0, 3.0, 4.0) });
        for bad in ["", "1,2", "1,2,3:", "1,2,3:x", "nan,0,0", "1,2,3:1:2"] {
            let e = parse_point(bad).unwrap_err().to_string();
            assert!(e.contains("--point"), "{bad}: {e}");
        }
    }
}

//! Camera and light transforms, fitted to the scene's bounds.
use crate::scene::{Aabb, Camera, Light};
use glam::{Mat4, Vec3};

/// Vulkan's clip space has y pointing down: flip it so images come out upright.
fn flip_y(mut proj: Mat4) -> Mat4 {
    proj.y_axis.y = -proj.y_axis.y;
    proj
}

fn up_for(dir: Vec3) -> Vec3 {
    if dir.normalize().dot(Vec3::Y).abs() > 0.99 {
        Vec3::Z
    } else {
        Vec3::Y
    }
}

/// Near and far distances of `bounds` along the view of `view` (right-handed,
/// looking down -z), with a small margin; the near plane never closer than
/// `min_near_fraction` of the far distance.
fn depth_range(view: &Mat4, bounds: &Aabb, min_near_fraction: f32) -> (f32, f32) {
    let (mut zmin, mut zmax) = (f32::INFINITY, f32::NEG_INFINITY);
    for c in bounds.corners() {
        let z = -view.transform_point3(c).z;
        zmin = zmin.min(z);
        zmax = zmax.max(z);
    }
    let far = (zmax * 1.01).max(bounds.diagonal() * 1e-3).max(1e-6);
    let near = (zmin * 0.99).max(far * min_near_fraction);
    (near, far)
}

/// View-projection of `camera` for an image of aspect `width / height`, its
/// depth range fitted to the scene.
pub fn camera_view_proj(camera: &Camera, aspect: f32, bounds: &Aabb) -> Mat4 {
    let view = Mat4::look_at_rh(camera.eye, camera.target, camera.up);
    let (near, far) = depth_range(&view, bounds, 1e-4);
    flip_y(Mat4::perspective_rh(camera.yfov, aspect, near, far)) * view
}

/// The light's view-projections (one per shadow-map layer) and the world size
/// of a shadow texel: absolute for a directional light, per unit distance
/// from the light otherwise.
pub struct LightFrustum {
    pub view_proj: Vec<Mat4>,
    pub texel_size: f32,
}

/// Fits the light's frustum tightly to the scene's bounds: an orthographic
/// box around the bounds for a directional light, a perspective cone of the
/// spot's outer angle, or six 90° cube faces for a point light.
pub fn light_frustum(light: &Light, bounds: &Aabb, shadow_size: u32) -> LightFrustum {
    let size = shadow_size as f32;
    match *light {
        Light::Directional { direction, .. } => {
            let centre = bounds.center();
            let radius = (bounds.diagonal() * 0.5).max(1e-6);
            let view = Mat4::look_at_rh(centre - direction * radius * 2.0, centre, up_for(direction));
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            for c in bounds.corners() {
                let v = view.transform_point3(c);
                lo = lo.min(v);
                hi = hi.max(v);
            }
            // Two texels of margin so that PCF taps at the edge stay inside.
            let width = (hi.x - lo.x).max(hi.y - lo.y).max(1e-6);
            let pad = width / size * 2.0;
            let proj = Mat4::orthographic_rh(lo.x - pad, hi.x + pad, lo.y - pad, hi.y + pad, -hi.z - pad, -lo.z + pad);
            LightFrustum { view_proj: vec![proj * view], texel_size: (width + 2.0 * pad) / size }
        }
        Light::Spot { position, direction, outer_cone, .. } if shadow_layers(light) == 1 => {
            // The cone, or the narrower cone around the axis that holds the
            // whole scene (its box's corners) when the scene is smaller.
            let scene_half_angle = bounds
                .corners()
                .iter()
                .map(|c| (*c - position).normalize_or_zero())
                .map(|d| if d.dot(direction) > 0.0 { d.dot(direction).clamp(-1.0, 1.0).acos() } else { f32::INFINITY })
                .fold(0.0, f32::max);
            let fov = (2.0 * outer_cone.min(scene_half_angle) * 1.02).max(1f32.to_radians());
            let view = Mat4::look_at_rh(position, position + direction, up_for(direction));
            let (near, far) = depth_range(&view, bounds, 1e-3);
            let proj = Mat4::perspective_rh(fov, 1.0, near, far);
            LightFrustum { view_proj: vec![proj * view], texel_size: 2.0 * (fov * 0.5).tan() / size }
        }
        Light::Spot { position, .. } | Light::Point { position, .. } => cube_frustum(position, bounds, size),
    }
}

/// Widest spot cone (half-angle) one perspective shadow map covers well;
/// wider spots use the six cube faces of a point light.
pub const MAX_SINGLE_MAP_SPOT_CONE_DEG: f32 = 60.0;

/// Shadow-map layers a light needs: six cube faces for a point light or a
/// spot wider than `MAX_SINGLE_MAP_SPOT_CONE_DEG`, else one.
pub fn shadow_layers(light: &Light) -> u32 {
    match *light {
        Light::Directional { .. } => 1,
        Light::Spot { outer_cone, .. } if outer_cone <= MAX_SINGLE_MAP_SPOT_CONE_DEG.to_radians() => 1,
        _ => 6,
    }
}

/// Six cube faces (+x, -x, +y, -y, +z, -z, the order shaders/common/lighting.glsl
/// selects them in), each a little wider than 90° so that the 3x3 PCF taps and
/// the normal offset of a lookup near a seam stay inside its face.
fn cube_frustum(position: Vec3, bounds: &Aabb, size: f32) -> LightFrustum {
    const MARGIN_TEXELS: f32 = 4.0;
    let faces = [
        (Vec3::X, Vec3::NEG_Y),
        (Vec3::NEG_X, Vec3::NEG_Y),
        (Vec3::Y, Vec3::Z),
        (Vec3::NEG_Y, Vec3::NEG_Z),
        (Vec3::Z, Vec3::NEG_Y),
        (Vec3::NEG_Z, Vec3::NEG_Y),
    ];
    let far = bounds.corners().iter().map(|c| (*c - position).length()).fold(0.0, f32::max) * 1.01;
    let far = far.max(1e-6);
    let near = far * 1e-3;
    // tan(half-angle) such that the 90° face ends MARGIN_TEXELS inside the map.
    let tan_half = size / (size - 2.0 * MARGIN_TEXELS);
    let proj = Mat4::perspective_rh(2.0 * tan_half.atan(), 1.0, near, far);
    let view_proj = faces.iter().map(|&(dir, up)| proj * Mat4::look_at_rh(position, position + dir, up)).collect();
    LightFrustum { view_proj, texel_size: 2.0 * tan_half / size }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb { min: Vec3::ZERO, max: Vec3::ONE }
    }

    #[test]
    fn directional_frustum_contains_the_scene_tightly() {
        let light = Light::Directional { direction: Vec3::new(-1.0, -1.0, 0.0).normalize(), irradiance: Vec3::ONE };
        let f = light_frustum(&light, &unit_box(), 1024);
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for c in unit_box().corners() {
            let p = f.view_proj[0].project_point3(c);
            lo = lo.min(p);
            hi = hi.max(p);
        }
        assert!(lo.x >= -1.0 && hi.x <= 1.0 && lo.y >= -1.0 && hi.y <= 1.0 && lo.z >= 0.0 && hi.z <= 1.0, "{lo} {hi}");
        // Tight: the scene spans nearly the whole frustum along its widest axis.
        assert!(hi.x - lo.x > 1.98 || hi.y - lo.y > 1.98, "{lo} {hi}");
    }

    #[test]
    fn point_light_faces_cover_every_direction() {
        let light = Light::Point { position: Vec3::splat(0.5), intensity: Vec3::ONE };
        let f = light_frustum(&light, &unit_box(), 512);
        for dir in [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z, Vec3::ONE.normalize()] {
            let p = Vec3::splat(0.5) + dir * 0.4;
            let inside = f.view_proj.iter().any(|vp| {
                let c = *vp * p.extend(1.0);
                let n = c.truncate() / c.w;
                c.w > 0.0 && n.x.abs() <= 1.0 && n.y.abs() <= 1.0 && (0.0..=1.0).contains(&n.z)
            });
            assert!(inside, "direction {dir} not covered");
        }
    }

    #[test]
    fn spot_frustum_narrows_to_a_small_scene() {
        // A 0.2-wide box 10 units below a spot with a 50° cone: the frustum
        // follows the box (about ±0.8°), not the cone.
        let bounds = Aabb { min: Vec3::new(-0.1, -10.1, -0.1), max: Vec3::new(0.1, -9.9, 0.1) };
        let spot = |cone: f32| Light::Spot {
            position: Vec3::ZERO,
            direction: Vec3::NEG_Y,
            intensity: Vec3::ONE,
            inner_cone: 0.0,
            outer_cone: cone.to_radians(),
        };
        let narrow = light_frustum(&spot(50.0), &bounds, 512);
        let wide_scene = Aabb { min: Vec3::splat(-100.0), max: Vec3::new(100.0, -1.0, 100.0) };
        let cone = light_frustum(&spot(50.0), &wide_scene, 512);
        assert!(narrow.texel_size < cone.texel_size / 20.0, "{} vs {}", narrow.texel_size, cone.texel_size);
        // Every corner of the small box is inside the narrowed frustum.
        for c in bounds.corners() {
            let p = narrow.view_proj[0].project_point3(c);
            assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0 && (0.0..=1.0).contains(&p.z), "{c} → {p}");
        }
    }
}

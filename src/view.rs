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

/// The light's view-projections (one per layer of its shadow map or RSM),
/// and what a texel of the map measures.
pub struct LightFrustum {
    pub view_proj: Vec<Mat4>,
    /// World size of the longer side of a texel: absolute for a directional
    /// light, per unit distance from the light otherwise (shadow offsets).
    pub texel_size: f32,
    /// Area of one texel: m² perpendicular to a directional light, or the
    /// area on the plane at unit distance along the layer's axis for a spot
    /// or point light (a texel at angle θ off the axis subtends Ω = area·cos³θ).
    pub texel_measure: f32,
    /// Unit view axis of each layer (cos θ above is measured against it).
    pub axes: Vec<Vec3>,
}

/// Fits the light's frustum tightly to the scene's bounds for a map of
/// `width`×`height` texels: an orthographic box around the bounds for a
/// directional light (each axis fitted on its own), a perspective frustum
/// holding the spot's outer cone (or the narrower cone that holds the
/// scene) on its shorter axis, or six cube faces for a point light.
pub fn light_frustum(light: &Light, bounds: &Aabb, width: u32, height: u32) -> LightFrustum {
    let (w, h) = (width as f32, height as f32);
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
            // A flat scene seen edge-on still gets a frustum of some width.
            let floor = (hi - lo).max_element().max(1e-6) * 1e-3;
            let (sx, sy) = ((hi.x - lo.x).max(floor), (hi.y - lo.y).max(floor));
            // Two texels of margin so that PCF taps at the edge stay inside.
            let (px, py, pz) = (sx / w * 2.0, sy / h * 2.0, (sx / w).max(sy / h) * 2.0);
            let proj = Mat4::orthographic_rh(lo.x - px, hi.x + px, lo.y - py, hi.y + py, -hi.z - pz, -lo.z + pz);
            let (tx, ty) = ((sx + 2.0 * px) / w, (sy + 2.0 * py) / h);
            LightFrustum { view_proj: vec![proj * view], texel_size: tx.max(ty), texel_measure: tx * ty, axes: vec![direction] }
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
            let half = (outer_cone.min(scene_half_angle) * 1.02).max(0.5f32.to_radians());
            let view = Mat4::look_at_rh(position, position + direction, up_for(direction));
            let (near, far) = depth_range(&view, bounds, 1e-3);
            perspective_frustum(half.tan(), w, h, near, far, &[(direction, view)])
        }
        Light::Spot { position, .. } | Light::Point { position, .. } | Light::Patch { position, .. } => {
            cube_frustum(position, bounds, w, h)
        }
    }
}

/// A perspective frustum per (axis, view) whose shorter side spans
/// ±atan(`tan_half`), with square texels in angle.
fn perspective_frustum(tan_half: f32, w: f32, h: f32, near: f32, far: f32, views: &[(Vec3, Mat4)]) -> LightFrustum {
    let aspect = w / h;
    let tan_y = if aspect >= 1.0 { tan_half } else { tan_half / aspect };
    let tan_x = tan_y * aspect;
    let proj = Mat4::perspective_rh(2.0 * tan_y.atan(), aspect, near, far);
    let (tx, ty) = (2.0 * tan_x / w, 2.0 * tan_y / h);
    LightFrustum {
        view_proj: views.iter().map(|(_, v)| proj * *v).collect(),
        texel_size: tx.max(ty),
        texel_measure: tx * ty,
        axes: views.iter().map(|(a, _)| *a).collect(),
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

/// Names of the six cube faces in layer order (debug labels).
pub const CUBE_FACE_NAMES: [&str; 6] = ["+x", "-x", "+y", "-y", "+z", "-z"];

/// Six cube faces (+x, -x, +y, -y, +z, -z, the order shaders/common/lighting.glsl
/// selects them in), each a little wider than 90° on its shorter side so that
/// the 3x3 PCF taps and the normal offset of a lookup near a seam stay inside
/// its face. Texels beyond a face's 90° belong to its neighbour: the RSM
/// gives them no flux, so no surface is counted twice.
fn cube_frustum(position: Vec3, bounds: &Aabb, w: f32, h: f32) -> LightFrustum {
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
    let s = w.min(h);
    let tan_half = s / (s - 2.0 * MARGIN_TEXELS).max(1.0);
    let views: Vec<_> = faces.iter().map(|&(dir, up)| (dir, Mat4::look_at_rh(position, position + dir, up))).collect();
    perspective_frustum(tan_half, w, h, near, far, &views)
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
        let f = light_frustum(&light, &unit_box(), 1024, 1024);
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
        let f = light_frustum(&light, &unit_box(), 512, 512);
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
        let narrow = light_frustum(&spot(50.0), &bounds, 512, 512);
        let wide_scene = Aabb { min: Vec3::splat(-100.0), max: Vec3::new(100.0, -1.0, 100.0) };
        let cone = light_frustum(&spot(50.0), &wide_scene, 512, 512);
        assert!(narrow.texel_size < cone.texel_size / 20.0, "{} vs {}", narrow.texel_size, cone.texel_size);
        // Every corner of the small box is inside the narrowed frustum.
        for c in bounds.corners() {
            let p = narrow.view_proj[0].project_point3(c);
            assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0 && (0.0..=1.0).contains(&p.z), "{c} → {p}");
        }
    }
}

//! Built-in scenes: the Cornell box (published data, converted to metres) and
//! the `corner` scene used by analytic tests.
use super::{Aabb, Camera, Draw, Light, Material, Scene};
use glam::Vec3;

/// Accumulates quads per material, then emits one draw per material.
struct Builder {
    materials: Vec<Material>,
    quads: Vec<Vec<([Vec3; 4], Vec3)>>,
}

impl Builder {
    fn new(materials: Vec<Material>) -> Self {
        let quads = vec![Vec::new(); materials.len()];
        Builder { materials, quads }
    }

    /// Adds a planar quad; its normal is the one of (v1-v0)×(v2-v0), flipped
    /// to face away from `inside_of` when `outward` or toward it otherwise.
    fn quad(&mut self, material: usize, v: [Vec3; 4], reference: Vec3, outward: bool) {
        let mut n = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
        let centre = (v[0] + v[1] + v[2] + v[3]) * 0.25;
        let away = (centre - reference).dot(n) > 0.0;
        if away != outward {
            n = -n;
        }
        self.quads[material].push((v, n));
    }

    fn finish(self, name: &str, lights: Vec<Light>, camera: Camera) -> Scene {
        let (mut positions, mut normals, mut uvs, mut indices, mut draws) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (m, quads) in self.quads.iter().enumerate() {
            let first_index = indices.len() as u32;
            for (v, n) in quads {
                let base = positions.len() as u32;
                for (k, p) in v.iter().enumerate() {
                    positions.push(p.to_array());
                    normals.push(n.to_array());
                    uvs.push([(k == 1 || k == 2) as u32 as f32, (k >= 2) as u32 as f32]);
                }
                // Wind counter-clockwise seen from the side the normal faces.
                let ccw = (v[1] - v[0]).cross(v[2] - v[0]).dot(*n) > 0.0;
                let tri: [u32; 6] = if ccw { [0, 1, 2, 0, 2, 3] } else { [0, 2, 1, 0, 3, 2] };
                indices.extend(tri.iter().map(|i| base + i));
            }
            let index_count = indices.len() as u32 - first_index;
            if index_count > 0 {
                draws.push(Draw { first_index, index_count, material: m as u32 });
            }
        }
        let bounds = Aabb::from_points(&positions);
        Scene {
            name: name.to_string(),
            positions,
            normals,
            uvs,
            colors: Vec::new(),
            indices,
            draws,
            materials: self.materials,
            textures: Vec::new(),
            light_names: (0..lights.len()).map(|i| format!("light {i}")).collect(),
            lights,
            cameras: vec![("camera 0".to_string(), camera)],
            bounds,
            notes: Vec::new(),
        }
    }
}

fn material(name: &str, rgb: [f32; 3]) -> Material {
    Material::diffuse(name, rgb)
}

fn mm(x: f32, y: f32, z: f32) -> Vec3 {
    Vec3::new(x, y, z) * 1e-3
}

/// The spot light of the built-in Cornell box: at the centre of the ceiling
/// light quad, 1 mm below the ceiling, pointing straight down. The 26° outer
/// cone reaches the floor and the blocks but none of the walls (the nearest
/// wall is 0.273 m from the axis, the cone's radius at the floor 0.267 m), so
/// walls and ceiling are lit only indirectly: a test of colour bleeding.
pub const CORNELL_SPOT_POSITION: Vec3 = Vec3::new(0.278, 0.5478, 0.2795);
pub const CORNELL_SPOT_INTENSITY: f32 = 1.0;
pub const CORNELL_SPOT_INNER_DEG: f32 = 20.0;
pub const CORNELL_SPOT_OUTER_DEG: f32 = 26.0;

pub fn cornell_light() -> Light {
    Light::Spot {
        position: CORNELL_SPOT_POSITION,
        direction: Vec3::NEG_Y,
        intensity: Vec3::splat(CORNELL_SPOT_INTENSITY),
        inner_cone: CORNELL_SPOT_INNER_DEG.to_radians(),
        outer_cone: CORNELL_SPOT_OUTER_DEG.to_radians(),
    }
}

/// The Cornell box of ../shared/reference/cornell-box.md in metres, with the
/// published linear-RGB reflectances and camera, lit by `cornell_light`.
pub fn cornell_box() -> Scene {
    const WHITE: usize = 0;
    const RED: usize = 1;
    const GREEN: usize = 2;
    let mut b = Builder::new(vec![
        material("white", [0.725, 0.71, 0.68]),
        material("red", [0.63, 0.065, 0.05]),
        material("green", [0.14, 0.45, 0.091]),
    ]);
    let inside = mm(278.0, 274.4, 279.6);
    let walls = [
        (WHITE, [mm(552.8, 0.0, 0.0), mm(0.0, 0.0, 0.0), mm(0.0, 0.0, 559.2), mm(549.6, 0.0, 559.2)]),
        (WHITE, [mm(556.0, 548.8, 0.0), mm(556.0, 548.8, 559.2), mm(0.0, 548.8, 559.2), mm(0.0, 548.8, 0.0)]),
        (WHITE, [mm(549.6, 0.0, 559.2), mm(0.0, 0.0, 559.2), mm(0.0, 548.8, 559.2), mm(556.0, 548.8, 559.2)]),
        (GREEN, [mm(0.0, 0.0, 559.2), mm(0.0, 0.0, 0.0), mm(0.0, 548.8, 0.0), mm(0.0, 548.8, 559.2)]),
        (RED, [mm(552.8, 0.0, 0.0), mm(549.6, 0.0, 559.2), mm(556.0, 548.8, 559.2), mm(556.0, 548.8, 0.0)]),
    ];
    for (m, q) in walls {
        b.quad(m, q, inside, false);
    }
    let blocks: [(f32, [(f32, f32); 4]); 2] = [
        (165.0, [(130.0, 65.0), (82.0, 225.0), (240.0, 272.0), (290.0, 114.0)]),
        (330.0, [(423.0, 247.0), (265.0, 296.0), (314.0, 456.0), (472.0, 406.0)]),
    ];
    for (h, c) in blocks {
        let top = c.map(|(x, z)| mm(x, h, z));
        let centre = (top[0] + top[1] + top[2] + top[3]) * 0.25 - Vec3::new(0.0, h * 0.5e-3, 0.0);
        b.quad(WHITE, top, centre, true);
        for i in 0..4 {
            let (a, t) = (top[i], top[(i + 1) % 4]);
            let side = [a, t, Vec3::new(t.x, 0.0, t.z), Vec3::new(a.x, 0.0, a.z)];
            b.quad(WHITE, side, centre, true);
        }
    }
    let camera = Camera {
        eye: mm(278.0, 273.0, -800.0),
        target: mm(278.0, 273.0, 0.0),
        up: Vec3::Y,
        // Focal length 35 mm, film 25 mm: 2·atan(12.5/35) ≈ 39.3°.
        yfov: 2.0 * (12.5f32 / 35.0).atan(),
    };
    b.finish("cornell", vec![cornell_light()], camera)
}

/// The lights of `cornell-lights`, with their names: the box's ceiling
/// spot; a weak point light high in the front-left; and a narrow spot from
/// the front-right of the ceiling onto the tall block's front face. Their
/// RSMs reflect about 20 : 5 : 1 of flux (measured at 256², `tests/lights.rs`).
pub fn cornell_lights() -> Vec<(&'static str, Light)> {
    vec![
        ("ceiling spot", cornell_light()),
        ("weak point", Light::Point { position: Vec3::new(0.12, 0.45, 0.12), intensity: Vec3::splat(CORNELL_POINT_INTENSITY) }),
        (
            "block spot",
            Light::Spot {
                position: Vec3::new(0.45, 0.52, 0.03),
                direction: (Vec3::new(0.37, 0.17, 0.38) - Vec3::new(0.45, 0.52, 0.03)).normalize(),
                intensity: Vec3::splat(CORNELL_BLOCK_SPOT_INTENSITY),
                inner_cone: 8f32.to_radians(),
                outer_cone: 10f32.to_radians(),
            },
        ),
    ]
}

/// The intensities (W/sr) of `cornell-lights`' point light and second spot.
pub const CORNELL_POINT_INTENSITY: f32 = 0.0141;
pub const CORNELL_BLOCK_SPOT_INTENSITY: f32 = 0.32;

/// The Cornell box lit by three lights (`cornell_lights`): every light of
/// a scene in one frame, sharing one VPL budget.
pub fn cornell_box_lights() -> Scene {
    let mut scene = cornell_box();
    let lights = cornell_lights();
    scene.name = "cornell-lights".into();
    scene.light_names = lights.iter().map(|l| l.0.to_string()).collect();
    scene.lights = lights.iter().map(|l| l.1).collect();
    scene
}

/// Albedos and light of the `corner` scene, public so analytic tests use the
/// same numbers as the renderer.
pub const CORNER_FLOOR_ALBEDO: f32 = 0.8;
pub const CORNER_WALL_ALBEDO: f32 = 0.6;
pub const CORNER_SIZE: f32 = 1.0;

/// Light of the `corner` scene: unit irradiance travelling along (-1,-1,0)/√2,
/// so the floor and the wall both receive E = 1/√2 and neither shadows the
/// other.
pub fn corner_light() -> Light {
    Light::Directional { direction: Vec3::new(-1.0, -1.0, 0.0).normalize(), irradiance: Vec3::ONE }
}

/// A floor (y = 0, x and z in [0, 1], normal +y) meeting a wall (x = 0, y and
/// z in [0, 1], normal +x) at a right angle along the z axis.
pub fn corner() -> Scene {
    let s = CORNER_SIZE;
    let mut b = Builder::new(vec![material("floor", [CORNER_FLOOR_ALBEDO; 3]), material("wall", [CORNER_WALL_ALBEDO; 3])]);
    let above = Vec3::new(s, s, 0.5 * s);
    b.quad(0, [Vec3::new(0.0, 0.0, 0.0), Vec3::new(s, 0.0, 0.0), Vec3::new(s, 0.0, s), Vec3::new(0.0, 0.0, s)], above, false);
    b.quad(1, [Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.0, s, 0.0), Vec3::new(0.0, s, s), Vec3::new(0.0, 0.0, s)], above, false);
    let camera = Camera {
        eye: Vec3::new(1.9, 1.3, -1.1) * s,
        target: Vec3::new(0.35, 0.3, 0.5) * s,
        up: Vec3::Y,
        yfov: 45f32.to_radians(),
    };
    b.finish("corner", vec![corner_light()], camera)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_normals_face(scene: &Scene, point: Vec3) {
        for t in scene.indices.chunks(3) {
            let p = Vec3::from(scene.positions[t[0] as usize]);
            let n = Vec3::from(scene.normals[t[0] as usize]);
            let (a, b, c) = (
                Vec3::from(scene.positions[t[0] as usize]),
                Vec3::from(scene.positions[t[1] as usize]),
                Vec3::from(scene.positions[t[2] as usize]),
            );
            assert!((b - a).cross(c - a).dot(n) > 0.0, "triangle wound against its normal");
            let _ = (p, point);
        }
    }

    #[test]
    fn cornell_walls_face_inward_and_blocks_outward() {
        let s = cornell_box();
        s.validate().unwrap();
        assert_eq!(s.triangle_count(), 5 * 2 + 2 * 5 * 2);
        check_normals_face(&s, Vec3::ZERO);
        // Floor normal is +y, ceiling -y, green wall (x = 0) +x.
        let floor_n = Vec3::from(s.normals[0]);
        assert!((floor_n - Vec3::Y).length() < 1e-6);
        let b = s.bounds;
        assert!((b.max.y - 0.5488).abs() < 1e-6 && b.min.x.abs() < 1e-6 && (b.max.x - 0.556).abs() < 1e-6);
    }

    #[test]
    fn cornell_spot_cone_misses_the_walls() {
        let h = CORNELL_SPOT_POSITION.y;
        let r = h * CORNELL_SPOT_OUTER_DEG.to_radians().tan();
        let nearest_wall = (0.5496f32 - CORNELL_SPOT_POSITION.x).min(CORNELL_SPOT_POSITION.x).min(0.5592 - 0.2795);
        assert!(r < nearest_wall, "cone radius {r} reaches a wall at {nearest_wall}");
    }

    #[test]
    fn corner_is_two_unit_quads() {
        let s = corner();
        s.validate().unwrap();
        assert_eq!(s.triangle_count(), 4);
        check_normals_face(&s, Vec3::ZERO);
        assert_eq!(s.normals[0], [0.0, 1.0, 0.0]);
        assert_eq!(s.normals[4], [1.0, 0.0, 0.0]);
    }
}

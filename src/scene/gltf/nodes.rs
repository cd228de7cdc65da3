//! The node hierarchy: the scene's roots, world transforms, and the cameras
//! and lights found on nodes (meshes are handed to mesh.rs). A node hidden
//! by KHR_node_visibility hides its meshes and lights and those of every
//! node below it; its cameras stay (as the extension says).
use super::{Camera, Light, Loader};
use crate::Result;
use glam::{Mat4, Quat, Vec3};

impl<'a> Loader<'a> {
    fn roots(&self) -> Vec<gltf::Node<'a>> {
        if let Some(scene) = self.doc.default_scene().or_else(|| self.doc.scenes().next()) {
            return scene.nodes().collect();
        }
        let mut is_child = vec![false; self.doc.nodes().len()];
        for node in self.doc.nodes() {
            for child in node.children() {
                is_child[child.index()] = true;
            }
        }
        self.doc.nodes().filter(|n| !is_child[n.index()]).collect()
    }

    /// Refuses, before any buffer is read, a scene whose flattened
    /// world-space copy would not fit in this machine's available memory
    /// (a heavily instanced scene of 118M triangles once aborted on a failed
    /// allocation). Counts every mesh instance's vertices and indices from
    /// the accessors (those that do not fit their buffer views are left to
    /// the reader, which says so).
    pub(super) fn check_memory(&self) -> Result<()> {
        let fits = |a: &gltf::Accessor| {
            let view = a.view().map_or(0, |v| v.length() as u128);
            a.count() as u128 * a.size() as u128 <= view
        };
        let count = |a: Option<gltf::Accessor>| a.filter(|a| fits(a)).map_or(0u128, |a| a.count() as u128);
        let mut seen = vec![false; self.doc.nodes().len()];
        let mut stack = self.roots();
        let (mut vertices, mut colored, mut indices, mut instances) = (0u128, 0u128, 0u128, 0u64);
        while let Some(node) = stack.pop() {
            if std::mem::replace(&mut seen[node.index()], true) {
                continue; // walk refuses a node reached twice
            }
            if matches!(self.node_visible(&node), Ok(false)) {
                continue; // hidden with everything below it
            }
            if let Some(mesh) = node.mesh() {
                instances += 1;
                for p in mesh.primitives() {
                    let v = count(p.get(&gltf::Semantic::Positions));
                    vertices += v;
                    if p.get(&gltf::Semantic::Colors(0)).is_some() {
                        colored += v;
                    }
                    indices += if p.indices().is_some() { count(p.indices()) } else { v };
                }
            }
            stack.extend(node.children());
        }
        // Per vertex a position, normal and uv (32 bytes; a colour, 8 more)
        // and per index 4, held twice at the most (the scene, and the GPU
        // upload's staging). Colours are counted for colourless vertices
        // too: once one primitive has them, every vertex does.
        let colors = if colored > 0 { 8 * vertices } else { 0 };
        let bytes = 2 * (32 * vertices + colors + 4 * indices);
        let Some(available) = available_memory() else { return Ok(()) };
        if bytes > available as u128 {
            let gb = |b: f64| b / 1e9;
            return Err(self.err(format!(
                "the scene would need about {:.1} GB of memory to flatten ({vertices} vertices and {indices} indices in {instances} mesh instances), \
                 more than the {:.1} GB this machine has available",
                gb(bytes as f64),
                gb(available as f64)
            )));
        }
        Ok(())
    }

    pub(super) fn walk(&mut self) -> Result<()> {
        let doc = self.doc;
        let roots = self.roots();
        let mut visited = vec![false; doc.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4, bool)> = roots.into_iter().rev().map(|n| (n, Mat4::IDENTITY, true)).collect();
        let mut hidden = 0usize;
        while let Some((node, parent, parent_visible)) = stack.pop() {
            let i = node.index();
            if visited[i] {
                return Err(self.err(format!(
                    "node {i} is reached twice in the node hierarchy (a node may have only one parent, and no cycles)"
                )));
            }
            visited[i] = true;
            let local = match node.transform() {
                gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
                gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
                    let q = Quat::from_array(rotation);
                    let q = if q.length_squared() > 0.0 { q.normalize() } else { Quat::IDENTITY };
                    Mat4::from_scale_rotation_translation(scale.into(), q, translation.into())
                }
            };
            let world = parent * local;
            if !world.is_finite() {
                return Err(self.err(format!("node {} has a non-finite transform", node_label(&node))));
            }
            let visible = parent_visible && self.node_visible(&node)?;
            if let Some(camera) = node.camera() {
                self.add_camera(&node, &camera, &world)?;
            }
            if !visible {
                hidden += (node.mesh().is_some() || node.light().is_some()) as usize;
            } else {
                if let Some(light) = node.light() {
                    self.add_light(&node, &light, &world)?;
                }
                if let Some(mesh) = node.mesh() {
                    self.add_mesh(&mesh, &world)?;
                }
            }
            let children: Vec<_> = node.children().collect();
            for child in children.into_iter().rev() {
                stack.push((child, world, visible));
            }
        }
        self.hidden_nodes = hidden;
        if hidden > 0 {
            let nodes = if hidden == 1 { "node with a mesh or a light is" } else { "nodes with a mesh or a light are" };
            self.notes.push(format!(
                "{hidden} {nodes} hidden by KHR_node_visibility (visible: false on them or above) and not rendered"
            ));
        }
        Ok(())
    }

    /// KHR_node_visibility's `visible` of `node` (default true).
    fn node_visible(&self, node: &gltf::Node) -> Result<bool> {
        let Some(ext) = node.extension_value("KHR_node_visibility") else { return Ok(true) };
        match ext.get("visible") {
            None => Ok(true),
            Some(serde_json::Value::Bool(v)) => Ok(*v),
            Some(other) => {
                Err(self.err(format!("node {}'s KHR_node_visibility.visible is {other}, not a boolean", node_label(node))))
            }
        }
    }

    fn add_camera(&mut self, node: &gltf::Node, camera: &gltf::Camera, world: &Mat4) -> Result<()> {
        let name = camera.name().map(|n| format!("'{n}'")).unwrap_or_else(|| format!("{}", camera.index()));
        match camera.projection() {
            gltf::camera::Projection::Orthographic(_) => {
                if self.ignored_ortho.is_none() {
                    self.ignored_ortho = Some(name);
                }
            }
            gltf::camera::Projection::Perspective(p) => {
                let yfov = p.yfov();
                if !(yfov > 0.0 && yfov < std::f32::consts::PI) {
                    return Err(
                        self.err(format!("camera {name} has a vertical field of view of {yfov} radians (it must lie in (0, π))"))
                    );
                }
                let eye = world.transform_point3(Vec3::ZERO);
                let forward = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
                let mut up = world.transform_vector3(Vec3::Y).normalize_or_zero();
                if forward == Vec3::ZERO {
                    return Err(self.err(format!(
                        "camera {name} on node {} has a degenerate transform (no view direction)",
                        node_label(node)
                    )));
                }
                if up == Vec3::ZERO || up.cross(forward).length() < 1e-4 {
                    up = if forward.y.abs() < 0.99 { Vec3::Y } else { Vec3::Z };
                }
                let label = camera.name().map(str::to_string).unwrap_or_else(|| format!("camera {}", camera.index()));
                self.cameras.push((label, Camera { eye, target: eye + forward, up, yfov }));
            }
        }
        Ok(())
    }

    fn add_light(&mut self, node: &gltf::Node, light: &gltf::khr_lights_punctual::Light, world: &Mat4) -> Result<()> {
        use gltf::khr_lights_punctual::Kind;
        let name = light.name().map(|n| format!("'{n}'")).unwrap_or_else(|| format!("{}", light.index()));
        let power = Vec3::from(light.color()) * light.intensity();
        if !power.is_finite() || power.min_element() < 0.0 {
            let [r, g, b] = power.to_array().map(super::number);
            return Err(self.err(format!("light {name} has a negative or non-finite colour × intensity [{r}, {g}, {b}]")));
        }
        let position = world.transform_point3(Vec3::ZERO);
        let direction = world.transform_vector3(Vec3::NEG_Z).normalize_or_zero();
        let needs_direction = !matches!(light.kind(), Kind::Point);
        if needs_direction && direction == Vec3::ZERO {
            return Err(self.err(format!("light {name} on node {} has a degenerate transform (no direction)", node_label(node))));
        }
        self.light_names.push(light.name().map(str::to_string).unwrap_or_else(|| format!("light {}", light.index())));
        self.lights.push(match light.kind() {
            Kind::Directional => Light::Directional { direction, irradiance: power },
            Kind::Point => Light::Point { position, intensity: power },
            Kind::Spot { inner_cone_angle, outer_cone_angle } => {
                let (inner, outer) = (inner_cone_angle, outer_cone_angle);
                if !(outer > 0.0 && outer <= std::f32::consts::FRAC_PI_2 + 1e-6 && inner >= 0.0 && inner <= outer) {
                    return Err(self.err(format!(
                        "spot light {name} has cone angles inner {inner} and outer {outer} radians (need 0 ≤ inner ≤ outer ≤ π/2, outer > 0)"
                    )));
                }
                Light::Spot { position, direction, intensity: power, inner_cone: inner, outer_cone: outer }
            }
        });
        Ok(())
    }
}

fn node_label(node: &gltf::Node) -> String {
    match node.name() {
        Some(n) => format!("{} ('{n}')", node.index()),
        None => node.index().to_string(),
    }
}

/// MemAvailable of /proc/meminfo, in bytes (None where it cannot be read).
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

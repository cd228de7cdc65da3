//! The glTF loader (src/scene/gltf/) on bad input: every malformed file
//! gives one clear error naming the file, and none panics.
mod common;
use common::gltf_files::*;
use serde_json::json;
use vplab::scene::gltf;

// ---------------------------------------------------------------------------
// Bad input

#[test]
fn bad_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (b, good) = good_triangle();
    let good_path = b.write_gltf(d, "good.gltf", good.clone());
    load_ok(&good_path);
    let good_text = std::fs::read(&good_path).unwrap();
    let good_glb = glb(&b.doc(None, good.clone()), &b.bin);

    must_fail(&d.join("does-not-exist.gltf"), "not found");

    let p = d.join("empty.gltf");
    std::fs::write(&p, b"").unwrap();
    must_fail(&p, "empty");

    let p = d.join("truncated.gltf");
    std::fs::write(&p, &good_text[..good_text.len() / 2]).unwrap();
    must_fail(&p, "truncated");

    let p = d.join("garbage.gltf");
    std::fs::write(&p, b"this is not json").unwrap();
    must_fail(&p, "malformed glTF JSON");

    let p = write_json(d, "foo.gltf", &json!({"foo": 1}));
    must_fail(&p, "asset");

    let p = write_json(d, "v1.gltf", &json!({"asset": {"version": "1.0"}}));
    must_fail(&p, "version '1.0'");

    let p = d.join("cut.glb");
    std::fs::write(&p, &good_glb[..good_glb.len() / 2]).unwrap();
    must_fail(&p, "truncated");

    let p = d.join("header.glb");
    std::fs::write(&p, &good_glb[..7]).unwrap();
    must_fail(&p, "truncated");

    // The header's length is right but the BIN chunk claims more.
    let mut bad = good_glb.clone();
    let json_len = u32::from_le_bytes(bad[12..16].try_into().unwrap()) as usize;
    let bin_at = 20 + json_len;
    bad[bin_at..bin_at + 4].copy_from_slice(&1000u32.to_le_bytes());
    let p = d.join("chunk.glb");
    std::fs::write(&p, &bad).unwrap();
    must_fail(&p, "BIN chunk");

    let mut bad = good_glb.clone();
    bad[..4].copy_from_slice(b"gLTF");
    let p = d.join("magic.glb");
    std::fs::write(&p, &bad).unwrap();
    must_fail(&p, "magic");

    let mut bad = good_glb.clone();
    bad[4] = 1;
    let p = d.join("version.glb");
    std::fs::write(&p, &bad).unwrap();
    must_fail(&p, "version 1");

    let p = d.join("nobin.gltf");
    std::fs::write(&p, serde_json::to_vec(&b.doc(Some("missing.bin"), good.clone())).unwrap()).unwrap();
    let m = must_fail(&p, "not found");
    assert!(m.contains("missing.bin"), "{m}");

    let p = d.join("nobinchunk.glb");
    // A GLB whose JSON refers to the BIN chunk, but which has none.
    let mut only_json = Vec::new();
    let mut js = serde_json::to_vec(&b.doc(None, good.clone())).unwrap();
    while !js.len().is_multiple_of(4) {
        js.push(b' ');
    }
    only_json.extend_from_slice(b"glTF");
    only_json.extend_from_slice(&2u32.to_le_bytes());
    only_json.extend_from_slice(&((20 + js.len()) as u32).to_le_bytes());
    only_json.extend_from_slice(&(js.len() as u32).to_le_bytes());
    only_json.extend_from_slice(b"JSON");
    only_json.extend_from_slice(&js);
    std::fs::write(&p, &only_json).unwrap();
    must_fail(&p, "binary chunk");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@");
    must_fail(&write_json(d, "base64.gltf", &doc), "base64");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["buffers"][0]["byteLength"] = json!(b.bin.len() + 100);
    must_fail(&write_json(d, "buflen.gltf", &doc), "byteLength");

    // Accessor 0 (POSITION) reads past the end of its view.
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][0]["count"] = json!(4);
    let m = must_fail(
        &write_json(d, "accessor.gltf", &doc),
        "accessor 0 (POSITION of mesh 'tri') reads past the end of buffer view 0",
    );
    assert!(m.contains("needs bytes 0..48"), "{m}");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][0]["byteOffset"] = json!(4);
    must_fail(&write_json(d, "offset.gltf", &doc), "reads past the end of buffer view 0");

    // An accessor count near 2^63 must not overflow (a multiple of 3: one
    // that is not is refused first, as it needs no reading).
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][1]["count"] = json!(3u64 << 61);
    must_fail(&write_json(d, "hugecount.gltf", &doc), "reads past the end of buffer view 1");

    // Buffer view 1 (the indices) lies outside the buffer.
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["bufferViews"][1]["byteOffset"] = json!(b.bin.len());
    must_fail(&write_json(d, "view.gltf", &doc), "buffer view 1 (bytes 42..48) is out of range of buffer 0, which has 42 bytes");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["bufferViews"][0]["byteStride"] = json!(8);
    must_fail(&write_json(d, "stride.gltf", &doc), "byteStride");

    // Index out of range of the vertices.
    let mut bb = Builder::default();
    let pos = bb.vec3(&TRI);
    let idx = bb.indices(&[0, 1, 57], 5123);
    let p = bb.write_gltf(d, "index.gltf", one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx})));
    must_fail(&p, "index 57 is out of range for 3 vertices in mesh 'tri'");

    for (mode, name) in [(0, "POINTS"), (1, "LINES"), (2, "LINE_LOOP"), (3, "LINE_STRIP")] {
        let mut doc = b.doc(Some(&b.data_uri()), good.clone());
        doc["meshes"][0]["primitives"][0]["mode"] = json!(mode);
        let m = must_fail(
            &write_json(d, &format!("mode{mode}.gltf"), &doc),
            &format!("unsupported primitive mode {name} in mesh 'tri'"),
        );
        assert!(m.contains("only triangles"), "{m}");
    }

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["meshes"][0]["primitives"][0]["mode"] = json!(9);
    must_fail(&write_json(d, "mode9.gltf", &doc), "invalid glTF: meshes[0].primitives[0].mode");

    // NaN (and infinity) in positions, normals and texture coordinates.
    // (NaN normals are repaired instead: see nan_normals_are_regenerated.)
    for (attr, value, name) in
        [("POSITION", f32::NAN, "nan_pos"), ("POSITION", f32::INFINITY, "inf_pos"), ("TEXCOORD_0", f32::NAN, "nan_uv")]
    {
        let mut bb = Builder::default();
        let mut pts = TRI;
        let nrm = [[0.0, 0.0, 1.0]; 3];
        let mut uv = [[0.0, 0.0]; 3];
        match attr {
            "POSITION" => pts[1][1] = value,
            _ => uv[0][1] = value,
        }
        let pos = bb.vec3(&pts);
        let nrm = bb.vec3(&nrm);
        let uv = bb.vec2(&uv);
        let doc = one_mesh(json!({"attributes": {"POSITION": pos, "NORMAL": nrm, "TEXCOORD_0": uv}}));
        let p = bb.write_gltf(d, &format!("{name}.gltf"), doc);
        let m = must_fail(&p, "non-finite");
        assert!(m.contains(attr), "{m}");
    }

    let mut bb = Builder::default();
    let nrm = bb.vec3(&[[0.0, 0.0, 1.0]; 3]);
    let p = bb.write_gltf(d, "nopos.gltf", one_mesh(json!({"attributes": {"NORMAL": nrm}})));
    must_fail(&p, "mesh 'tri' has no POSITION attribute");

    let mut bb = Builder::default();
    let pos = bb.vec3(&TRI);
    let idx = bb.indices(&[0, 1, 2, 0], 5121);
    let p = bb.write_gltf(d, "four.gltf", one_mesh(json!({"attributes": {"POSITION": pos}, "indices": idx})));
    must_fail(&p, "4 indices, which is not a multiple of 3");

    let mut bb = Builder::default();
    let pos = bb.vec3(&[[0.0; 3]; 4]);
    let p = bb.write_gltf(d, "fourverts.gltf", one_mesh(json!({"attributes": {"POSITION": pos}})));
    must_fail(&p, "not a multiple of 3");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][1]["componentType"] = json!(5126);
    must_fail(&write_json(d, "floatidx.gltf", &doc), "indices must be unsigned integers");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][0]["type"] = json!("VEC2");
    must_fail(&write_json(d, "vec2pos.gltf", &doc), "has type VEC2, expected VEC3");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(7);
    must_fail(&write_json(d, "posindex.gltf", &doc), "refers to accessor 7");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["meshes"][0]["primitives"][0]["indices"] = json!(9);
    must_fail(&write_json(d, "idxindex.gltf", &doc), "invalid glTF: meshes[0].primitives[0].indices");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
    doc["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
    must_fail(&write_json(d, "draco.gltf", &doc), "KHR_draco_mesh_compression");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["scenes"][0]["nodes"] = json!([]);
    must_fail(&write_json(d, "nothing.gltf", &doc), "no triangles");

    let p = write_json(d, "minimal.gltf", &json!({"asset": {"version": "2.0"}}));
    must_fail(&p, "no triangles");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    must_fail(&write_json(d, "cycle.gltf", &doc), "reached twice");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["nodes"] = json!([{"scale": [1e30, 1e30, 1e30], "children": [1]}, {"scale": [1e30, 1e30, 1e30], "mesh": 0}]);
    must_fail(&write_json(d, "overflow.gltf", &doc), "non-finite transform");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["images"] = json!([{"uri": "missing.png"}]);
    doc["textures"] = json!([{"source": 0}]);
    doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    let m = must_fail(&write_json(d, "noimage.gltf", &doc), "not found");
    assert!(m.contains("missing.png"), "{m}");

    // An image that cannot be decoded (issue 19: a KTX2 image refused the
    // whole scene) leaves its material with the factor alone, and a note.
    let p = d.join("notpng.png");
    std::fs::write(&p, b"not an image").unwrap();
    doc["images"] = json!([{"uri": "notpng.png", "name": "bark"}]);
    doc["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = json!([0.5, 0.25, 0.125, 1.0]);
    let scene = load_ok(&write_json(d, "badimage.gltf", &doc));
    assert_eq!(scene.materials[0].base_color_texture, None);
    assert_eq!(scene.materials[0].base_color_factor, [0.5, 0.25, 0.125, 1.0]);
    assert!(scene.textures.is_empty());
    assert!(
        scene.notes.iter().any(|n| n.contains("image 0 ('bark') cannot be decoded") && n.contains("baseColorFactor alone")),
        "{:?}",
        scene.notes
    );

    // Animations are ignored, so one with no target node
    // (KHR_animation_pointer) does not refuse the file (issue 19).
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["extensionsUsed"] = json!(["KHR_animation_pointer"]);
    doc["animations"] = json!([{
        "channels": [{"sampler": 0, "target": {"path": "pointer", "extensions": {"KHR_animation_pointer": {"pointer": "/nodes/0/translation"}}}}],
        "samplers": [{"input": 0, "output": 0}],
    }]);
    let scene = load_ok(&write_json(d, "pointer.gltf", &doc));
    assert!(scene.notes.iter().any(|n| n.contains("1 animation ignored")), "{:?}", scene.notes);

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "spot"}]}});
    doc["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    must_fail(&write_json(d, "spot.gltf", &doc), "invalid glTF");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["extensions"] = json!({"KHR_lights_punctual": {"lights": [{"type": "spot", "spot": {"outerConeAngle": 2.0}}]}});
    doc["nodes"][0]["extensions"] = json!({"KHR_lights_punctual": {"light": 0}});
    must_fail(&write_json(d, "cone.gltf", &doc), "cone angles");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["buffers"][0]["uri"] = json!("http://example.invalid/x.bin");
    must_fail(&write_json(d, "http.gltf", &doc), "scheme");

    // A directory is not a file.
    must_fail(d, "cannot be read");
}

/// Every prefix and many single-byte corruptions of a valid .glb and .gltf
/// either load or fail with an error naming the file: never a panic.
/// Issue 19: only regular files are read (a FIFO once hung, /dev/zero read
/// until the kernel killed vplab), and fields outside what glTF allows or
/// what f32 holds are refused, each naming the file and the field.
#[test]
fn special_files_and_out_of_range_fields_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (b, good) = good_triangle();
    let fifo = d.join("pipe.gltf");
    assert!(std::process::Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    must_fail(&fifo, "a FIFO (named pipe), not a regular file");
    must_fail(std::path::Path::new("/dev/zero"), "a character device, not a regular file");
    must_fail(d, "a directory, not a regular file");

    // A buffer that is a FIFO, or a device, is not read either.
    let fifo_bin = d.join("pipe.bin");
    assert!(std::process::Command::new("mkfifo").arg(&fifo_bin).status().unwrap().success());
    let p = b.write_gltf(d, "fifobuffer.gltf", good.clone());
    let mut doc: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    doc["buffers"][0]["uri"] = json!("pipe.bin");
    let m = must_fail(&write_json(d, "fifobuffer.gltf", &doc), "FIFO");
    assert!(m.contains("buffer 0"), "{m}");
    doc["buffers"][0]["uri"] = json!("file:///dev/zero");
    must_fail(&write_json(d, "zerobuffer.gltf", &doc), "a character device");

    // A buffer file longer than its byteLength is read for byteLength bytes.
    let long = d.join("long.bin");
    let mut bytes = b.bin.clone();
    bytes.extend(std::iter::repeat_n(0u8, 1000));
    std::fs::write(&long, &bytes).unwrap();
    doc["buffers"][0]["uri"] = json!("long.bin");
    load_ok(&write_json(d, "long.gltf", &doc));

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["accessors"][1]["normalized"] = json!(true);
    must_fail(&write_json(d, "normindex.gltf", &doc), "accessor 1 (indices of mesh 'tri') is normalized, which glTF forbids");

    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["materials"] = json!([{"pbrMetallicRoughness": {"baseColorFactor": [1.5, 0.5, 0.5, 1.0]}}]);
    doc["meshes"][0]["primitives"][0]["material"] = json!(0);
    must_fail(&write_json(d, "factor.gltf", &doc), "material 0's baseColorFactor [1.5, 0.5, 0.5, 1.0] lies outside [0, 1]");

    // Emission: a negative strength, and a strength whose product overflows f32.
    for (name, strength, keyword) in [
        ("negative", json!(-1.0), "KHR_materials_emissive_strength -1 is not a finite number ≥ 0"),
        ("overflow", json!(1e38), "overflows f32"),
    ] {
        let mut doc = b.doc(Some(&b.data_uri()), good.clone());
        doc["extensionsUsed"] = json!(["KHR_materials_emissive_strength"]);
        doc["materials"] = json!([{"emissiveFactor": [1.0, 1.0, 0.5], "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": strength}}}]);
        if name == "overflow" {
            doc["materials"][0]["emissiveFactor"] = json!([100.0, 1.0, 1.0]);
        }
        doc["meshes"][0]["primitives"][0]["material"] = json!(0);
        must_fail(&write_json(d, &format!("emissive_{name}.gltf"), &doc), keyword);
    }

    for (name, node) in [
        ("scale", json!({"mesh": 0, "scale": [1e19, 1e19, 1e19]})),
        ("translation", json!({"mesh": 0, "translation": [3e38, 0.0, 0.0]})),
    ] {
        let mut doc = b.doc(Some(&b.data_uri()), good.clone());
        doc["nodes"][0] = node;
        let m = must_fail(&write_json(d, &format!("{name}.gltf"), &doc), "beyond the ±1e15 m vplab holds");
        assert!(m.contains("mesh 'tri'"), "{m}");
    }
    // A scene too large for this machine's memory is refused before any
    // buffer is read, with its numbers: a 1 TiB buffer (a sparse file,
    // nothing on disk) of positions.
    let huge = d.join("huge.bin");
    std::fs::File::create(&huge).unwrap().set_len(1 << 40).unwrap();
    let n = (1u64 << 40) / 36 * 3; // whole triangles
    let doc = json!({
        "asset": {"version": "2.0"},
        "buffers": [{"uri": "huge.bin", "byteLength": 1u64 << 40}],
        "bufferViews": [{"buffer": 0, "byteLength": n * 12}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 1]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "nodes": [{"mesh": 0}], "scenes": [{"nodes": [0]}], "scene": 0,
    });
    let m = must_fail(&write_json(d, "huge.gltf", &doc), "to load and upload to the GPU needs about");
    assert!(m.contains(&format!("flattened to {n} vertices and {n} indices in 1 mesh instances,")), "{m}");
    assert!(m.contains("; this process may use "), "{m}");

    // Large but held: 1e12 m.
    let mut doc = b.doc(Some(&b.data_uri()), good.clone());
    doc["nodes"][0] = json!({"mesh": 0, "scale": [1e12, 1e12, 1e12]});
    load_ok(&write_json(d, "large.gltf", &doc));
}

#[test]
fn corrupted_files_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let (mut b, mut doc) = good_triangle();
    let nrm = b.vec3(&[[0.0, 0.0, 1.0]; 3]);
    doc["meshes"][0]["primitives"][0]["attributes"]["NORMAL"] = json!(nrm);
    let glb_bytes = glb(&b.doc(None, doc.clone()), &b.bin);
    let text = serde_json::to_vec(&b.doc(Some(&b.data_uri()), doc)).unwrap();
    for (name, bytes) in [("c.glb", &glb_bytes), ("c.gltf", &text)] {
        let path = d.join(name);
        let mut variants: Vec<Vec<u8>> = (0..bytes.len()).step_by(3).map(|n| bytes[..n].to_vec()).collect();
        for i in (0..bytes.len()).step_by(3) {
            for v in [0u8, b'9', b'"'] {
                let mut c = bytes.clone();
                c[i] = v;
                variants.push(c);
            }
        }
        for v in variants {
            std::fs::write(&path, &v).unwrap();
            let r = std::panic::catch_unwind(|| gltf::load(&path));
            match r {
                Ok(Ok(s)) => check_scene(&s, name),
                Ok(Err(e)) => {
                    let m = format!("{e}");
                    assert!(m.contains(&path.display().to_string()), "{m}");
                    assert!(!m.contains("reader failed"), "relied on catching a panic: {m}");
                }
                Err(_) => panic!("{name}: loading a corrupted file panicked: {:?}", String::from_utf8_lossy(&v)),
            }
        }
    }
}

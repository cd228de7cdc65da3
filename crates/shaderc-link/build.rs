//! Debian 12 ships shaderc as `libshaderc_combined.a`, which shaderc-sys picks
//! with `prefer-static-linking`, but the archive does not contain glslang or
//! SPIRV-Tools. Link Debian's static copies of those (and the C++ runtime)
//! explicitly. Where they are absent (another distribution), emit nothing and
//! let shaderc-sys find or build what it needs.
use std::path::Path;

const LIBS: &[&str] = &[
    "glslang",
    "MachineIndependent",
    "OSDependent",
    "GenericCodeGen",
    "OGLCompiler",
    "SPIRV",
    "HLSL",
    "glslang-default-resource-limits",
    "SPIRV-Tools-opt",
    "SPIRV-Tools",
];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=SHADERC_LIB_DIR");
    let dirs = ["/usr/lib/x86_64-linux-gnu", "/usr/lib/aarch64-linux-gnu", "/usr/lib64", "/usr/lib"];
    let Some(dir) =
        dirs.iter().find(|d| Path::new(d).join("libglslang.a").exists() && Path::new(d).join("libshaderc_combined.a").exists())
    else {
        return;
    };
    println!("cargo:rustc-link-search=native={dir}");
    for lib in LIBS {
        if Path::new(dir).join(format!("lib{lib}.a")).exists() {
            println!("cargo:rustc-link-lib=static={lib}");
        }
    }
    println!("cargo:rustc-link-lib=dylib=stdc++");
    println!("cargo:rustc-link-lib=dylib=pthread");
}

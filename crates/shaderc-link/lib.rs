//! Empty on purpose: this crate exists for its build script, which tells the
//! linker about the static glslang and SPIRV-Tools libraries that Debian's
//! `libshaderc_combined.a` leaves out. A build script cannot add link flags to
//! itself, so vplab's build.rs depends on this crate to get them.

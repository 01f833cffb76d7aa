//! `slicerig::io::load` on arbitrary bytes named `.glb`, or `.gltf` when they start
//! like JSON (so both the binary container and the JSON form with data: URIs are hit).
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "load_file.rs"]
mod load_file;

fuzz_target!(|data: &[u8]| {
    let json = data
        .iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'{');
    load_file::load_as(if json { "gltf" } else { "glb" }, data);
});

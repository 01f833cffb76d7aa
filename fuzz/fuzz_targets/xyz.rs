//! `slicerig::io::load` on arbitrary bytes named `.xyz`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "load_file.rs"]
mod load_file;

fuzz_target!(|data: &[u8]| load_file::load_as("xyz", data));

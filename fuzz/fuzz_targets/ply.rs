//! `slicerig::io::load` on arbitrary bytes named `.ply`. (It found a hang: an ascii
//! element with no properties and a huge count; the reader now skips such elements.)
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "load_file.rs"]
mod load_file;

fuzz_target!(|data: &[u8]| {
    load_file::load_as("ply", data);
});

//! Shared by the reader targets: `slicerig::io` has no in-memory entry point, so each
//! input is written to one scratch file per process (in RAM where /dev/shm exists)
//! and read back through `slicerig::io::load`, exactly as the command line reads it.

use std::path::PathBuf;

fn scratch(ext: &str) -> PathBuf {
    let shm = PathBuf::from("/dev/shm");
    let dir = if shm.is_dir() {
        shm
    } else {
        std::env::temp_dir()
    };
    dir.join(format!("slicerig-fuzz-{}.{ext}", std::process::id()))
}

/// Loads `data` as a file with extension `ext`. Errors are fine; a panic, an abort or a
/// hang is a finding.
pub fn load_as(ext: &str, data: &[u8]) {
    let path = scratch(ext);
    if std::fs::write(&path, data).is_err() {
        return;
    }
    if let Ok(g) = slicerig::io::load(&path) {
        // What load promises: finite points, at least MIN_POINTS, triangles in range.
        assert!(g.positions.len() >= slicerig::io::MIN_POINTS);
        assert!(g.positions.iter().all(|p| p.is_finite()));
        let n = g.positions.len();
        assert!(g.triangles.iter().flatten().all(|&i| (i as usize) < n));
    }
}

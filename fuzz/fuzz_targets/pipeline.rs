//! The skeleton stage on arbitrary point sets: bytes → f32 triples →
//! `slicerig::skeleton::extract`, then the rig on what it returns.
//!
//! The first byte picks how the rest is read: odd → raw little-endian f32 triples
//! (non-finite ones dropped, as `io::load` refuses them), even → one byte per
//! coordinate on a 0..1 lattice, which gives the fuzzer clouds with some structure.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use slicerig::skeleton::{self, SkeletonParams};

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let points: Vec<Vec3> = if mode & 1 == 1 {
        rest.chunks_exact(12)
            .map(|c| {
                let f = |k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
                Vec3::new(f(0), f(4), f(8))
            })
            .filter(|p| p.is_finite())
            .collect()
    } else {
        rest.chunks_exact(3)
            .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) / 255.0)
            .collect()
    };
    let params = SkeletonParams::default();
    // A cloud has no mesh seams to cut along.
    if let Ok(r) = skeleton::extract(&points, &[], &params) {
        assert!(r.up.is_finite() && r.front.is_finite());
        let (up, front, height) = slicerig::pipeline::body_frame(&points, &r, None, None);
        let rig = slicerig::rig::build_rig(&r.skeleton, up, front, height);
        for j in &rig.joints {
            assert!(j.position.is_finite(), "joint {:?} not finite", j.bone);
        }
    }
});

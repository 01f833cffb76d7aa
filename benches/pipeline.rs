//! `cargo bench`: wall time of every stage on this machine, and peak memory.
//! Figures go in the README; nothing here asserts a time.

use glam::Vec3;
use slicerig::pipeline::{self, OutFrame, RigOptions, SurfaceMode};
use slicerig::skeleton::{extract, SkeletonParams};
use std::path::Path;
use std::time::Instant;

fn best_of<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..n {
        let t = Instant::now();
        let v = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    (best, out.expect("n > 0"))
}

/// Each triangle split into four (edge midpoints shared), so vertex counts grow ×4.
fn subdivide(g: &slicerig::geometry::Geometry) -> slicerig::geometry::Geometry {
    let mut positions = g.positions.clone();
    let mut mid = std::collections::HashMap::new();
    let mut triangles = Vec::with_capacity(g.triangles.len() * 4);
    let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            positions.push((positions[a as usize] + positions[b as usize]) * 0.5);
            (positions.len() - 1) as u32
        })
    };
    for t in &g.triangles {
        let ab = midpoint(t[0], t[1], &mut positions);
        let bc = midpoint(t[1], t[2], &mut positions);
        let ca = midpoint(t[2], t[0], &mut positions);
        triangles.extend([[t[0], ab, ca], [ab, t[1], bc], [ca, bc, t[2]], [ab, bc, ca]]);
    }
    slicerig::geometry::Geometry {
        positions,
        triangles,
    }
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .map(|l| l.to_string())
        })
        .and_then(|l| {
            l.split_whitespace()
                .nth(1)
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map(|kb| kb / 1024.0)
        .unwrap_or(f64::NAN)
}

fn main() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mesh = slicerig::io::load(&root.join("samples/mesh.obj")).expect("sample mesh");
    let params = SkeletonParams::default();

    println!("| what | wall |\n|---|---|");
    let (t, cloud) = best_of(3, || slicerig::io::sample_surface(&mesh, 1_000_000, 1));
    println!(
        "| sample 1,000,000 points on the 13k-vertex mesh | {:.1} ms |",
        t * 1e3
    );
    let (t, r) = best_of(5, || extract(&cloud, &[], &params).expect("skeleton"));
    println!(
        "| **1M-point cloud to skeleton, total** | **{:.1} ms** |",
        t * 1e3
    );
    for (stage, s) in &r.stages.timings {
        println!("| &nbsp;&nbsp;{stage} | {:.1} ms |", s * 1e3);
    }
    let scan_path = root.join("samples/scan.ply");
    let (t, scan) = best_of(5, || slicerig::io::load(&scan_path).expect("scan"));
    println!(
        "| load samples/scan.ply (115k points) | {:.1} ms |",
        t * 1e3
    );
    let (t, (pts, sk)) = best_of(5, || {
        pipeline::skeleton_of(&scan_path, &scan, &params).expect("skeleton")
    });
    println!("| scan to skeleton | {:.1} ms |", t * 1e3);
    // The clearance step alone (part of the line above; not run for a rig written alone),
    // on the scan's skeleton before the step: `sk` has been through it already.
    let raw = extract(&pts, &[], &params).expect("skeleton");
    let (t, _) = best_of(5, || {
        let mut again = raw.clone();
        slicerig::skeleton::keep_inside(&mut again, &pts);
        again
    });
    println!(
        "| &nbsp;&nbsp;of which: skeleton kept inside (ray parity) | {:.1} ms |",
        t * 1e3
    );
    let (t, rig) = best_of(20, || {
        let (up, front, h) = pipeline::body_frame(&pts, &sk, None, None);
        slicerig::rig::build_rig(&sk.skeleton, up, front, h)
    });
    println!(
        "| skeleton to rig (joints, frame, stature) | {:.2} ms |",
        t * 1e3
    );
    let (t, _) = best_of(5, || slicerig::rig::skin::skin_weights(&mesh, &rig));
    println!(
        "| skin weights, 13k-vertex mesh (bone heat) | {:.1} ms |",
        t * 1e3
    );
    let dense = slicerig::geometry::Geometry {
        positions: cloud.clone(),
        triangles: Vec::new(),
    };
    let (t, _) = best_of(3, || slicerig::rig::skin::skin_weights(&dense, &rig));
    println!("| skin weights, 1M-point cloud | {:.1} ms |", t * 1e3);
    let big = subdivide(&subdivide(&mesh));
    let (t, _) = best_of(3, || slicerig::rig::skin::skin_weights(&big, &rig));
    println!(
        "| skin weights, {}-vertex mesh (the sample subdivided twice) | {:.1} ms |",
        big.positions.len(),
        t * 1e3
    );
    // The surface's seams, found only when a mesh's first reading fails.
    let mesh_pts = pipeline::slicing_points(&mesh);
    let (t, _) = best_of(5, || pipeline::surface_seams(&mesh, &mesh_pts));
    println!("| seams of the 13k-vertex mesh | {:.1} ms |", t * 1e3);
    let big_pts = pipeline::slicing_points(&big);
    let (t, _) = best_of(3, || pipeline::surface_seams(&big, &big_pts));
    println!(
        "| seams of the {}-vertex mesh | {:.1} ms |",
        big.positions.len(),
        t * 1e3
    );
    let opts = RigOptions {
        params,
        naming: slicerig::rig::Naming::Vrm,
        frame: OutFrame::Gltf,
        up: None,
        front: None,
        allow_doubtful: false,
        surface: SurfaceMode::Points,
        faces: None,
    };
    let (t, _) = best_of(5, || {
        pipeline::rig_file(&root.join("samples/mesh.obj"), &opts).expect("rig")
    });
    println!(
        "| whole rig of samples/mesh.obj (load → weights) | {:.1} ms |",
        t * 1e3
    );
    let (t, _) = best_of(5, || pipeline::rig_file(&scan_path, &opts).expect("rig"));
    println!(
        "| whole rig of samples/scan.ply (load → weights) | {:.1} ms |",
        t * 1e3
    );
    // Clouds of one body at two densities, read from PLY like a user's file.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"));
    for n in [100_000usize, 1_000_000] {
        let path = dir.join(format!("bench_cloud_{n}.ply"));
        let pts = slicerig::io::sample_surface(&mesh, n, 1);
        std::fs::write(&path, slicerig::io::ply_points_bytes(&pts)).expect("write the cloud");
        let (t, out) = best_of(3, || pipeline::rig_file(&path, &opts).expect("rig"));
        println!(
            "| whole rig of a {n}-point cloud of samples/mesh.obj (load → weights) | {:.1} ms |",
            t * 1e3
        );
        for (step, s) in out.timings.iter().filter(|(s, _)| s.starts_with("skin")) {
            println!("| &nbsp;&nbsp;{step} | {:.1} ms |", s * 1e3);
        }
        let _ = std::fs::remove_file(&path);
    }
    // The six poses of one dev body, as the Pinocchio comparison runs them.
    let humans = root.join("../shared/data/humans");
    let poses = [
        "apose",
        "arms_forward",
        "crouch",
        "one_arm_up",
        "tpose",
        "walk",
    ];
    if humans.is_dir() {
        let (t, _) = best_of(3, || {
            for p in poses {
                let path = humans.join(format!("neutral_{p}.obj"));
                pipeline::rig_file(&path, &opts).expect("rig");
            }
        });
        println!(
            "| whole rigs of the six neutral_*.obj dev meshes, one after another (load → weights) | {:.1} ms |",
            t * 1e3
        );
    }
    println!("\npeak memory (VmHWM): {:.0} MB", peak_rss_mb());
}

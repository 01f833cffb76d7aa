//! A dense point cloud of a mesh, for timing big inputs: `cargo run --release --example
//! dense_cloud -- MESH N OUT.ply [SEED]` samples N points uniformly over the mesh's
//! surface (the same sampler and seed 1 as `cargo bench`) and writes them as a binary PLY.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [mesh, n, out, rest @ ..] = args.as_slice() else {
        eprintln!("usage: dense_cloud MESH N OUT.ply [SEED]");
        std::process::exit(2);
    };
    let fail = |what: &str| -> ! {
        eprintln!("dense_cloud: {what}");
        std::process::exit(1)
    };
    let n: usize = n.parse().unwrap_or_else(|_| fail("N must be a count"));
    let seed: u64 = match rest.first() {
        Some(s) => s.parse().unwrap_or_else(|_| fail("SEED must be a number")),
        None => 1,
    };
    let g = slicerig::io::load(std::path::Path::new(mesh)).unwrap_or_else(|e| fail(&e.to_string()));
    let points = slicerig::io::sample_surface(&g, n, seed);
    let bytes = slicerig::io::ply_points_bytes(&points);
    std::fs::write(out, bytes).unwrap_or_else(|e| fail(&e.to_string()));
    eprintln!("dense_cloud: wrote {} points to {out}", points.len());
}

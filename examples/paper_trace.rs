//! Prints the paper's steps on one scan, slice by slice (`--slicing horizontal`'s
//! trace): regions, their centres, areas, labels and the winding rule's verdict.
//! `cargo run --release --example paper_trace -- SCAN [LAYERS] [GRID_SIZE_M]`

use slicerig::skeleton::slice::Slicing;
use slicerig::skeleton::{paper, SkeletonParams};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: paper_trace SCAN [LAYERS] [GRID_SIZE_M]");
        std::process::exit(2);
    };
    let g = slicerig::io::load(std::path::Path::new(path)).expect("a scan");
    let pts = slicerig::pipeline::slicing_points(&g);
    let params = SkeletonParams {
        slicing: Slicing::Horizontal,
        layers: args.get(2).and_then(|s| s.parse().ok()).unwrap_or(30),
        grid_size: Some(args.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.02)),
        ..SkeletonParams::default()
    };
    let t = paper::trace(&pts, &params).expect("a trace");
    let labels = t.labels.as_ref();
    println!(
        "h {:.4}  mu {:.4}  reference layer {:?}  main {:?}",
        t.thickness,
        t.params.grid_size,
        labels.map(|l| l.reference_layer),
        labels.map(|l| l.main)
    );
    for (i, r) in t.regions.iter().enumerate() {
        println!(
            "layer {:2} region {:4} pts {:5} centre ({:+.3} {:+.3} {:+.3}) area {:.4} label {:?} inside {}",
            r.layer,
            i,
            r.points.len(),
            r.centre.x,
            r.centre.y,
            r.centre.z,
            r.area,
            labels.map(|l| l.label[i]),
            t.inside[i]
        );
    }
    println!("named: {:?}", t.named.as_ref().map(|_| "ok"));
    println!("tree and ends: {:?}", t.tree_and_ends());
}

use glam::Vec3;
use std::io::Read;
fn load(path: &str) -> Vec<Vec3> {
    if path.ends_with(".obj") {
        return std::fs::read_to_string(path)
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("v "))
            .map(|l| {
                let v: Vec<f32> = l[2..]
                    .split_whitespace()
                    .map(|x| x.parse().unwrap())
                    .collect();
                Vec3::new(v[0], v[1], v[2])
            })
            .collect();
    }
    let mut data = Vec::new();
    std::fs::File::open(path)
        .unwrap()
        .read_to_end(&mut data)
        .unwrap();
    let hdr_end = data.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
    let hdr = String::from_utf8_lossy(&data[..hdr_end]);
    let n: usize = hdr
        .lines()
        .find(|l| l.starts_with("element vertex"))
        .unwrap()
        .split_whitespace()
        .nth(2)
        .unwrap()
        .parse()
        .unwrap();
    let props = hdr.lines().filter(|l| l.starts_with("property")).count();
    let stride = props * 4;
    (0..n)
        .map(|i| {
            let o = hdr_end + i * stride;
            let f =
                |k: usize| f32::from_le_bytes(data[o + 4 * k..o + 4 * k + 4].try_into().unwrap());
            Vec3::new(f(0), f(1), f(2))
        })
        .collect()
}
fn main() {
    let args: Vec<String> = std::env::args().collect();
    for path in &args[1..] {
        let pts = load(path);
        let t = std::time::Instant::now();
        let mut p = slicerig::skeleton::SkeletonParams::default();
        if let Ok(g) = std::env::var("GRID") {
            p.grid_cells = g.parse().unwrap();
        }
        if let Ok(g) = std::env::var("LAYERS") {
            p.layers = g.parse().unwrap();
        }
        let r = slicerig::skeleton::extract(&pts, &p);
        if r.is_err() {
            if let Ok(d) = std::env::var("DEBUG_DIR") {
                let st = slicerig::skeleton::decompose(&pts, &p).unwrap();
                slicerig::debug::write_stages(
                    std::path::Path::new(&d)
                        .join(path.rsplit('/').next().unwrap())
                        .as_path(),
                    &pts,
                    &st,
                    Vec3::Y,
                    Vec3::Z,
                )
                .unwrap();
            }
        }
        let dt = t.elapsed().as_secs_f32() * 1000.0;
        if let (Ok(d), Ok(r)) = (std::env::var("DEBUG_DIR"), &r) {
            slicerig::debug::write_skeleton_stages(
                std::path::Path::new(&d)
                    .join(path.rsplit('/').next().unwrap())
                    .as_path(),
                &pts,
                r,
            )
            .unwrap();
        }
        match r {
            Err(e) => {
                println!("{path}: ERROR {}", e.0);
                let mut sc = slicerig::draw::Scene::default();
                sc.points = pts.iter().map(|p| (*p, [120, 120, 120])).collect();
                slicerig::draw::render_views(
                    std::path::Path::new("/tmp/fail.png"),
                    &sc,
                    Vec3::Y,
                    Vec3::Z,
                    500,
                )
                .unwrap();
            }
            Ok(r) => {
                let sk = &r.skeleton;
                let gtp = path
                    .replace("_scan.ply", ".joints.json")
                    .replace(".ply", ".joints.json")
                    .replace(".obj", ".joints.json");
                let gt: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(&gtp).unwrap()).unwrap();
                let j = |n: &str| {
                    let a = &gt["joints"][n];
                    Vec3::new(
                        a[0].as_f64().unwrap() as f32,
                        a[1].as_f64().unwrap() as f32,
                        a[2].as_f64().unwrap() as f32,
                    )
                };
                let h = gt["height"].as_f64().unwrap() as f32;
                let end = |c: &slicerig::graph::Chain| sk.nodes[*c.nodes.last().unwrap()].position;
                let head_err = (end(&sk.head) - j("head")).length() / h * 100.0;
                let hand_err = |p: Vec3| {
                    ((p - j("leftHand"))
                        .length()
                        .min((p - j("rightHand")).length()))
                        / h
                        * 100.0
                };
                let foot_err = |p: Vec3| {
                    ((p - j("leftFoot"))
                        .length()
                        .min((p - j("rightFoot")).length()))
                        / h
                        * 100.0
                };
                let up_err = r.up.dot(Vec3::Y).clamp(-1.0, 1.0).acos().to_degrees();
                let fr_err = r.front.dot(Vec3::Z).clamp(-1.0, 1.0).acos().to_degrees();
                let inside = sk.nodes.iter().filter(|_| true).count();
                println!("{:45} {:5.0}ms nodes {:3} ends {} tree {} head {:4.1} hands {:4.1} {:4.1} feet {:4.1} {:4.1} up {:4.1}° front {:5.1}° conf {:.2} h {:.2} {}",
                    path.rsplit('/').next().unwrap(), dt, inside, sk.end_count(), sk.is_tree(), head_err,
                    hand_err(end(&sk.arms[0])), hand_err(end(&sk.arms[1])), foot_err(end(&sk.legs[0])), foot_err(end(&sk.legs[1])), up_err, fr_err, r.front_confidence, r.height, r.unit);
            }
        }
    }
}
#[allow(dead_code)]
fn unused() {}

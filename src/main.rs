//! The `slicerig` command line: a thin layer over the library.

use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use slicerig::batch::{self, BatchOptions, Record};
use slicerig::error::{Error, Result};
use slicerig::humanoid::Naming;
use slicerig::pipeline::{self, OutFrame, RigOptions};
use slicerig::skeleton::SkeletonParams;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

const EXIT_CODES: &str = "\
Exit codes:
  0  done (batch: every input rigged)
  2  bad input: the file cannot be read or is not a human shape (batch: at least one)
  1  internal or output error: an existing output without --force, a write that
     failed, a bug (batch: at least one, whatever the other inputs did)";

#[derive(Parser)]
#[command(
    name = "slicerig",
    version,
    about = "A scan of a human in, a rigged glTF character out."
)]
#[command(after_help = EXIT_CODES)]
struct Cli {
    /// No progress and no summary: only errors, on stderr.
    #[arg(short, long, global = true)]
    quiet: bool,
    /// Stage timings on stderr.
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Extract the curve skeleton and write it as JSON.
    #[command(after_help = EXIT_CODES)]
    Skeleton {
        /// Scan: .ply, .obj, .glb/.gltf, .xyz/.pts/.csv/.txt
        input: PathBuf,
        /// Output JSON file.
        #[arg(short, long)]
        output: PathBuf,
        #[command(flatten)]
        common: Common,
    },
    /// Rig the scan and write a skinned .glb.
    #[command(after_help = EXIT_CODES)]
    Rig {
        /// Scan: .ply, .obj, .glb/.gltf, .xyz/.pts/.csv/.txt
        input: PathBuf,
        /// Output .glb file.
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the rig's joints (parents, head, tail) as JSON.
        #[arg(long)]
        skeleton_json: Option<PathBuf>,
        /// What to write: glb (skinned mesh and joints) or bvh (the rest skeleton).
        #[arg(long, value_enum, default_value_t = FormatArg::Glb)]
        format: FormatArg,
        #[command(flatten)]
        rig: RigArgs,
        #[command(flatten)]
        common: Common,
    },
    /// Rig every scan of a folder or a glob into OUTDIR/<stem>.glb, in parallel, and
    /// write OUTDIR/report.jsonl (one JSON line per input).
    #[command(after_help = EXIT_CODES)]
    Batch {
        /// Folders (their .ply .obj .glb .gltf .xyz .pts .csv .txt files), globs with * and
        /// ? in the file name (quote them: 'scans/*_scan.ply'), or files.
        #[arg(required = true)]
        inputs: Vec<PathBuf>,
        /// Output folder (created if missing).
        #[arg(short, long)]
        output: PathBuf,
        /// Scans rigged at once (default: one per available core).
        #[arg(short, long, default_value_t = 0, hide_default_value = true)]
        jobs: usize,
        /// The report file (default: OUTDIR/report.jsonl).
        #[arg(long)]
        report: Option<PathBuf>,
        #[command(flatten)]
        rig: RigArgs,
        #[command(flatten)]
        common: Common,
    },
    /// Describe a scan: points, bounds, guessed unit, detected up and front, skeleton
    /// parts and heights. Writes nothing.
    #[command(after_help = EXIT_CODES)]
    Inspect {
        /// Scan: .ply, .obj, .glb/.gltf, .xyz/.pts/.csv/.txt
        input: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        params: ParamArgs,
    },
}

/// How the rig is named and framed.
#[derive(Args)]
struct RigArgs {
    /// Joint names: vrm (VRM 1.0 humanoid), mixamo, mixamo-prefix (mixamorig:Hips), blender (upper_arm.L).
    #[arg(long, value_enum, default_value_t = NamingArg::Vrm)]
    naming: NamingArg,
    /// Output frame: gltf (+Y up, +Z front, metres, feet on y = 0) or input (the scan's own coordinates).
    #[arg(long, value_enum, default_value_t = FrameArg::Gltf)]
    frame: FrameArg,
    /// The body's up direction in the input, overriding the guess: x, -y, +z or "0,1,0".
    #[arg(long, allow_hyphen_values = true)]
    up: Option<String>,
    /// The direction the body faces in the input, overriding the guess.
    #[arg(long, allow_hyphen_values = true)]
    front: Option<String>,
    /// Write a rig that fails its self-check anyway, with the failed checks in the glb's
    /// extras, the skeleton JSON and the batch report (status "doubtful").
    #[arg(long)]
    allow_doubtful: bool,
}

#[derive(Args)]
struct Common {
    /// Write a PNG of every stage (slices, centres, skeleton lines, skeleton) here
    /// (batch: into DIR/<stem>/).
    #[arg(long)]
    debug_dir: Option<PathBuf>,
    /// Replace an existing output file.
    #[arg(long)]
    force: bool,
    #[command(flatten)]
    params: ParamArgs,
}

/// The skeleton's parameters.
#[derive(Args)]
struct ParamArgs {
    /// Layers across the body's extent (m_layerTotal of eq. 2).
    #[arg(long, default_value_t = SkeletonParams::default().layers)]
    layers: usize,
    /// Grid cells across the body's extent (grid size μ = extent / cells).
    #[arg(long, default_value_t = SkeletonParams::default().grid_cells)]
    grid_cells: usize,
    /// Search step ξ of the connection rule, as a fraction of the extent.
    #[arg(long, default_value_t = SkeletonParams::default().search_step)]
    search_step: f32,
    /// Interpolation points per joining line (centralisation, Table 2).
    #[arg(long, default_value_t = SkeletonParams::default().interpolation_points)]
    interpolation_points: usize,
}

impl ParamArgs {
    fn params(&self) -> SkeletonParams {
        SkeletonParams {
            layers: self.layers.clamp(8, 1000),
            grid_cells: self.grid_cells.clamp(16, 1024),
            search_step: self.search_step.clamp(1e-4, 1.0),
            interpolation_points: self.interpolation_points.min(100),
            up: None,
        }
    }
}

impl RigArgs {
    /// The rig options; a bad direction is reported against `blame` (the input file,
    /// or the flag for a batch).
    fn options(&self, params: SkeletonParams, blame: &Path) -> Result<RigOptions> {
        let dir = |s: &Option<String>| {
            s.as_deref()
                .map(parse_dir)
                .transpose()
                .map_err(|m| Error::bad_input(blame, m))
        };
        let up = dir(&self.up)?;
        Ok(RigOptions {
            params: SkeletonParams { up, ..params },
            naming: match self.naming {
                NamingArg::Vrm => Naming::Vrm,
                NamingArg::Mixamo => Naming::Mixamo { prefix: false },
                NamingArg::MixamoPrefix => Naming::Mixamo { prefix: true },
                NamingArg::Blender => Naming::Blender,
            },
            frame: match self.frame {
                FrameArg::Gltf => OutFrame::Gltf,
                FrameArg::Input => OutFrame::Input,
            },
            up,
            front: dir(&self.front)?,
            allow_doubtful: self.allow_doubtful,
        })
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum NamingArg {
    Vrm,
    Mixamo,
    MixamoPrefix,
    Blender,
}

#[derive(Clone, Copy, ValueEnum)]
enum FrameArg {
    Gltf,
    Input,
}

fn parse_dir(s: &str) -> std::result::Result<Vec3, String> {
    let t = s.trim().to_ascii_lowercase();
    let axis = match t.as_str() {
        "x" | "+x" => Some(Vec3::X),
        "-x" => Some(-Vec3::X),
        "y" | "+y" => Some(Vec3::Y),
        "-y" => Some(-Vec3::Y),
        "z" | "+z" => Some(Vec3::Z),
        "-z" => Some(-Vec3::Z),
        _ => None,
    };
    if let Some(a) = axis {
        return Ok(a);
    }
    let v: Vec<f32> = t
        .split(',')
        .map(|c| c.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| format!("'{s}' is not a direction (x, -y, +z or \"0,1,0\")"))?;
    match v.as_slice() {
        [x, y, z] if Vec3::new(*x, *y, *z).length() > 1e-6 && Vec3::new(*x, *y, *z).is_finite() => {
            Ok(Vec3::new(*x, *y, *z).normalize())
        }
        _ => Err(format!("'{s}' is not a direction (x, -y, +z or \"0,1,0\")")),
    }
}

fn write_json_atomic(path: &Path, v: &serde_json::Value, force: bool) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::Internal(e.to_string()))?;
    batch::write_atomic(path, text.as_bytes(), force)
}

/// What goes to stderr besides errors.
#[derive(Clone, Copy)]
struct Ui {
    quiet: bool,
    verbose: bool,
}

impl Ui {
    /// Progress is drawn only for a person: stderr a terminal, and no -q.
    fn live(self) -> bool {
        !self.quiet && std::io::stderr().is_terminal()
    }

    /// A spinner with stage messages (hidden when not [`Ui::live`]).
    fn spinner(self) -> ProgressBar {
        if !self.live() {
            return ProgressBar::hidden();
        }
        let pb = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        if let Ok(style) = ProgressStyle::with_template("{spinner} {elapsed:>4} {msg}") {
            pb.set_style(style);
        }
        pb.enable_steady_tick(Duration::from_millis(120));
        pb
    }

    fn timings(self, what: &Path, timings: &[(String, f64)], total: f64) -> String {
        let w = timings
            .iter()
            .map(|(s, _)| s.chars().count())
            .max()
            .unwrap_or(0)
            .max(5);
        let mut s = format!("slicerig: {}: stage timings\n", what.display());
        for (name, t) in timings {
            s.push_str(&format!("  {name:<w$}  {t:8.3} s\n"));
        }
        s.push_str(&format!("  {:<w$}  {total:8.3} s", "total"));
        s
    }
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| p.display().to_string())
}

/// The output format of `rig`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FormatArg {
    Glb,
    Bvh,
}

fn rig_cmd(
    ui: Ui,
    input: &Path,
    output: &Path,
    skeleton_json: Option<&Path>,
    format: FormatArg,
    rig: &RigArgs,
    common: &Common,
) -> Result<()> {
    let start = Instant::now();
    batch::check_output(input, output, common.force)?;
    if let Some(sj) = skeleton_json {
        batch::check_output(input, sj, common.force)?;
    }
    let opts = rig.options(common.params.params(), input)?;
    let pb = ui.spinner();
    pb.set_message(format!(
        "{}: reading, slicing, rigging, weighting",
        file_name(input)
    ));
    let t = Instant::now();
    let out = pipeline::rig_file(input, &opts);
    let rig_seconds = t.elapsed().as_secs_f64();
    let out = out.inspect_err(|e| {
        pb.finish_and_clear();
        debug_after_failure(common, input, None, e);
    })?;
    let mut extra = Vec::new();
    let result = (|| {
        if let Some(dir) = &common.debug_dir {
            pb.set_message(format!("debug pictures into {}", dir.display()));
            let t = Instant::now();
            batch::write_debug(dir, &out, &opts)?;
            extra.push(("debug pictures", t.elapsed().as_secs_f64()));
        }
        pb.set_message(format!("writing {}", output.display()));
        let t = Instant::now();
        match format {
            FormatArg::Glb => pipeline::write_rig_glb(&out, input, output, &opts, common.force)?,
            FormatArg::Bvh => pipeline::write_rig_bvh(&out, output, &opts, common.force)?,
        }
        extra.push(("write output", t.elapsed().as_secs_f64()));
        if let Some(sj) = skeleton_json {
            let t = Instant::now();
            write_json_atomic(sj, &pipeline::rig_json(&out, &opts), common.force)?;
            extra.push(("write skeleton json", t.elapsed().as_secs_f64()));
        }
        Ok(())
    })();
    pb.finish_and_clear();
    result?;
    if !out.check.passed() && !ui.quiet {
        eprintln!(
            "slicerig: warning: {}: written with failed self-checks (--allow-doubtful): {}",
            input.display(),
            out.check.reason()
        );
    }
    if ui.verbose {
        let t = batch::rig_timings(&out, rig_seconds, &extra);
        eprintln!("{}", ui.timings(input, &t, start.elapsed().as_secs_f64()));
    }
    Ok(())
}

/// With `--debug-dir`, a scan that could not be rigged still gets the pictures of its
/// decomposition (slices, solid, centres, region tree), to see why. `loaded` is the
/// scan when the caller still holds it; otherwise it is read again.
fn debug_after_failure(
    common: &Common,
    input: &Path,
    loaded: Option<&slicerig::geometry::Geometry>,
    e: &Error,
) {
    let (Some(dir), Error::BadInput { .. }) = (&common.debug_dir, e) else {
        return;
    };
    let read;
    let g = match loaded {
        Some(g) => g,
        None => match slicerig::io::load(input) {
            Ok(g) => {
                read = g;
                &read
            }
            Err(_) => return,
        },
    };
    let pts = pipeline::slicing_points(g);
    // The error stays the one line it is; the pictures are a best effort.
    let seams = pipeline::surface_seams(g, &pts);
    let _ = slicerig::debug::write_failed_stages(dir, &pts, &seams, &common.params.params());
}

fn skeleton_cmd(ui: Ui, input: &Path, output: &Path, common: &Common) -> Result<()> {
    let start = Instant::now();
    batch::check_output(input, output, common.force)?;
    let pb = ui.spinner();
    pb.set_message(format!("{}: reading", file_name(input)));
    let result = (|| {
        let t = Instant::now();
        let g = slicerig::io::load(input)?;
        let read = t.elapsed().as_secs_f64();
        pb.set_message(format!("{}: slicing", file_name(input)));
        let (pts, r) = pipeline::skeleton_of(input, &g, &common.params.params())
            .inspect_err(|e| debug_after_failure(common, input, Some(&g), e))?;
        if let Some(dir) = &common.debug_dir {
            pb.set_message(format!("debug pictures into {}", dir.display()));
            slicerig::debug::write_skeleton_stages(dir, &pts, &r)
                .map_err(|e| Error::output(dir, e.to_string()))?;
        }
        pb.set_message(format!("writing {}", output.display()));
        write_json_atomic(output, &pipeline::skeleton_json(&r, input), common.force)?;
        let mut t: Vec<(String, f64)> = vec![("read".into(), read)];
        t.extend(r.stages.timings.iter().map(|(s, v)| (s.to_string(), *v)));
        Ok(t)
    })();
    pb.finish_and_clear();
    let t = result?;
    if ui.verbose {
        eprintln!("{}", ui.timings(input, &t, start.elapsed().as_secs_f64()));
    }
    Ok(())
}

/// Runs a batch; returns its exit code.
fn batch_cmd(
    ui: Ui,
    inputs: &[PathBuf],
    out_dir: &Path,
    jobs: usize,
    report: Option<&Path>,
    rig: &RigArgs,
    common: &Common,
) -> Result<i32> {
    let start = Instant::now();
    let opts = rig.options(common.params.params(), Path::new("--up/--front"))?;
    let found = batch::collect_inputs(inputs)?;
    for note in &found.notes {
        eprintln!("slicerig: {note}");
    }
    if found.files.is_empty() {
        return Err(Error::bad_input(
            inputs.first().map_or(Path::new("."), |p| p.as_path()),
            "no scan files to rig",
        ));
    }
    let report_path = report
        .map(Path::to_path_buf)
        .unwrap_or_else(|| out_dir.join("report.jsonl"));
    // Refused before any work: the report is an output like the others.
    if report_path.exists() && !common.force {
        return Err(Error::output(
            &report_path,
            "already exists; pass --force to replace it (or --report FILE)",
        ));
    }
    let bopts = BatchOptions {
        rig: &opts,
        out_dir,
        force: common.force,
        debug_dir: common.debug_dir.as_deref(),
        threads: jobs,
    };
    let pb = if ui.live() {
        ProgressBar::with_draw_target(Some(found.files.len() as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} ETA {eta} {msg}",
    ) {
        pb.set_style(style);
    }
    pb.enable_steady_tick(Duration::from_millis(200));
    let on_done = |r: &Record| {
        pb.inc(1);
        pb.set_message(file_name(&r.input));
        if let Some(e) = &r.error {
            pb.suspend(|| eprintln!("slicerig: {e}"));
        } else if ui.verbose {
            pb.suspend(|| eprintln!("{}", ui.timings(&r.input, &r.timings, r.seconds)));
        }
    };
    let records = batch::run(&found.files, &bopts, &on_done);
    pb.finish_and_clear();
    let records = records?;
    batch::write_atomic(
        &report_path,
        batch::report_jsonl(&records).as_bytes(),
        common.force,
    )?;
    if !ui.quiet {
        print!("{}", batch::summary_table(&records));
        println!(
            "{:.1} s; report: {}",
            start.elapsed().as_secs_f64(),
            report_path.display()
        );
    }
    Ok(batch::exit_code(&records))
}

/// The nearest axis' name when `d` is within about 10° of it.
fn axis_name(d: Vec3) -> &'static str {
    let names = [
        (Vec3::X, "+x"),
        (-Vec3::X, "-x"),
        (Vec3::Y, "+y"),
        (-Vec3::Y, "-y"),
        (Vec3::Z, "+z"),
        (-Vec3::Z, "-z"),
    ];
    names
        .iter()
        .find(|(a, _)| a.dot(d) > 0.985)
        .map_or("", |(_, n)| n)
}

fn inspect_cmd(input: &Path, json: bool, params: &ParamArgs) -> Result<()> {
    let g = slicerig::io::load(input)?;
    let (lo, hi) = g.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let mut v = serde_json::json!({
        "input": input.display().to_string(),
        "kind": if g.is_mesh() { "mesh" } else { "point cloud" },
        "points": g.positions.len(),
        "triangles": g.triangles.len(),
        "bounds": {"min": lo.to_array(), "max": hi.to_array(), "size": (hi - lo).to_array()},
    });
    // As `rig` does with no --up/--front, weights aside.
    let opts = pipeline::RigOptions {
        params: params.params(),
        naming: slicerig::humanoid::Naming::Vrm,
        frame: pipeline::OutFrame::Input,
        up: None,
        front: None,
        allow_doubtful: true,
    };
    let found = pipeline::rig_of(input, &g, &opts);
    match &found {
        Ok(r) => {
            let (sk, rig, stature) = (&r.skeleton, &r.rig, r.stature);
            let (up, front) = (&rig.up, &rig.front);
            let chains = &sk.skeleton;
            let n = |c: &slicerig::skeleton::graph::Chain| c.nodes.len();
            let obj = v
                .as_object_mut()
                .ok_or_else(|| Error::Internal("json".into()))?;
            obj.insert("unit".into(), sk.unit.into());
            obj.insert("to_metres".into(), sk.to_metres.into());
            obj.insert("up".into(), up.to_array().into());
            // Agreement of the two up estimates: feet → head on the skeleton, and
            // ankles → neck on a first rig.
            obj.insert(
                "up_confidence".into(),
                sk.up.dot(*up).clamp(0.0, 1.0).into(),
            );
            obj.insert("front".into(), front.to_array().into());
            obj.insert("front_confidence".into(), sk.front_confidence.into());
            obj.insert(
                "reading".into(),
                serde_json::to_value(sk.reading).map_err(|e| Error::Internal(e.to_string()))?,
            );
            obj.insert(
                "parts".into(),
                serde_json::json!({
                    "torso": n(&chains.torso),
                    "head": n(&chains.head),
                    "arms": [n(&chains.arms[0]), n(&chains.arms[1])],
                    "legs": [n(&chains.legs[0]), n(&chains.legs[1])],
                }),
            );
            obj.insert(
                "heights".into(),
                serde_json::json!({
                    "extent_along_up": sk.height,
                    "stature": stature,
                    "stature_m": stature * sk.to_metres,
                }),
            );
            obj.insert("joints".into(), rig.joints.len().into());
            obj.insert(
                "self_check".into(),
                serde_json::to_value(&r.check).map_err(|e| Error::Internal(e.to_string()))?,
            );
        }
        Err(e) => v["error"] = e.to_string().into(),
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&v).unwrap_or_default());
    } else {
        let f = |a: Vec3| format!("({:.4}, {:.4}, {:.4})", a.x, a.y, a.z);
        println!("input       {}", input.display());
        if g.is_mesh() {
            println!(
                "geometry    mesh: {} vertices, {} triangles",
                g.positions.len(),
                g.triangles.len()
            );
        } else {
            println!("geometry    point cloud: {} points", g.positions.len());
        }
        println!("bounds      min {} max {}", f(lo), f(hi));
        println!("size        {}", f(hi - lo));
        if let Ok(r) = &found {
            let (sk, stature) = (&r.skeleton, &r.stature);
            let (up, front) = (&r.rig.up, &r.rig.front);
            let c = &sk.skeleton;
            println!(
                "unit        {} (guessed from the height; 1 unit = {} m)",
                sk.unit, sk.to_metres
            );
            println!(
                "up          {} {} confidence {:.2}",
                f(*up),
                axis_name(*up),
                sk.up.dot(*up).clamp(0.0, 1.0)
            );
            println!(
                "front       {} {} confidence {:.2}",
                f(*front),
                axis_name(*front),
                sk.front_confidence
            );
            println!(
                "parts       nodes per chain: torso {}, head {}, arms {} + {}, legs {} + {}",
                c.torso.nodes.len(),
                c.head.nodes.len(),
                c.arms[0].nodes.len(),
                c.arms[1].nodes.len(),
                c.legs[0].nodes.len(),
                c.legs[1].nodes.len()
            );
            println!(
                "heights     extent along up {:.4}, stature {:.4} ({:.3} m)",
                sk.height,
                stature,
                stature * sk.to_metres
            );
            let verdict = if r.check.passed() {
                "passes".to_string()
            } else {
                format!("fails: {}", r.check.reason())
            };
            println!(
                "self-check  confidence {:.2}, {verdict}",
                r.check.confidence
            );
            println!("reading     {}", sk.reading);
        }
    }
    found.map(|_| ())
}

fn run(cli: Cli) -> Result<i32> {
    let ui = Ui {
        quiet: cli.quiet,
        verbose: cli.verbose && !cli.quiet,
    };
    match &cli.cmd {
        Cmd::Skeleton {
            input,
            output,
            common,
        } => skeleton_cmd(ui, input, output, common).map(|_| 0),
        Cmd::Rig {
            input,
            output,
            skeleton_json,
            format,
            rig,
            common,
        } => rig_cmd(
            ui,
            input,
            output,
            skeleton_json.as_deref(),
            *format,
            rig,
            common,
        )
        .map(|_| 0),
        Cmd::Batch {
            inputs,
            output,
            jobs,
            report,
            rig,
            common,
        } => batch_cmd(ui, inputs, output, *jobs, report.as_deref(), rig, common),
        Cmd::Inspect {
            input,
            json,
            params,
        } => inspect_cmd(input, *json, params).map(|_| 0),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => ExitCode::from(code.clamp(0, 255) as u8),
        Err(e) => {
            eprintln!("slicerig: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

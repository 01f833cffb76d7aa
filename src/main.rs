//! The `slicerig` command line: a thin layer over the library (its parts in `cli/`).

mod cli;

use clap::{Parser, Subcommand};
use cli::args::{self, Common, FormatArg, ParamArgs, RigArgs};
use cli::batch::{BatchArgs, ReportCmd};
use cli::checks;
use cli::pictures::{self, debug_after_failure};
use cli::ui::{self, count, file_name, Ui};
use indicatif::ProgressBar;
use slicerig::batch;
use slicerig::error::{Error, Result};
use slicerig::motion::Motion;
use slicerig::pipeline::{self, RigOptions, RigOutput};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

const EXIT_CODES: &str = "\
Exit codes:
  0  done (batch: every input rigged)
  2  bad input: the file cannot be read or is not a human shape, or the flags
     contradict each other or the output's name (batch: at least one)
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
    /// No progress, warnings or summary: only errors, on stderr.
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
    /// Rig the scan and write a skinned .glb, a VRM 1.0 avatar (.vrm), or the rest
    /// skeleton as .bvh.
    #[command(after_help = EXIT_CODES)]
    Rig {
        /// Scan: .ply, .obj, .glb/.gltf, .xyz/.pts/.csv/.txt
        input: PathBuf,
        /// Output file: .glb (skinned mesh and joints), .vrm (a VRM 1.0 avatar: the glb
        /// turned into VRM's T-pose unless that would tear the surface, with the VRMC_vrm
        /// humanoid and a meta whose author and licence you must set) or .bvh (the rest
        /// skeleton).
        #[arg(short, long)]
        output: PathBuf,
        /// Also write the rig's joints (parents, head, tail) as JSON.
        #[arg(long)]
        skeleton_json: Option<PathBuf>,
        /// What to write: glb, vrm or bvh (default: from the output's extension, which
        /// must agree with it).
        #[arg(long, value_enum)]
        format: Option<FormatArg>,
        /// A motion capture clip to retarget onto the rig: a .bvh, or a skinned .glb/.gltf
        /// rig's animation (see --clip); the glb carries it as an animation.
        #[arg(long, value_name = "CLIP")]
        motion: Option<PathBuf>,
        /// Which animation of a .glb/.gltf --motion source (by name; default the first).
        #[arg(long, value_name = "NAME", requires = "motion")]
        clip: Option<String>,
        #[command(flatten)]
        rig: RigArgs,
        #[command(flatten)]
        common: Common,
    },
    /// Retarget a motion capture clip onto a rig slicerig made and write the glb with
    /// the clip as an animation (the rig's own file is left as it is).
    #[command(after_help = EXIT_CODES)]
    Animate {
        /// A rigged .glb written by `slicerig rig` (any naming preset).
        rig: PathBuf,
        /// The clip: a .bvh, or a skinned .glb/.gltf rig's animation (CMU, Mixamo,
        /// MakeHuman, Unreal-style skeletons; mapped by their shape, not their names).
        clip: PathBuf,
        /// Which animation of a .glb/.gltf source (by name; default the first).
        #[arg(long = "clip", value_name = "NAME")]
        clip_name: Option<String>,
        /// Output .glb.
        #[arg(short, long)]
        output: PathBuf,
        /// Overwrite an existing output.
        #[arg(long)]
        force: bool,
    },
    /// Rig every scan of a folder or a glob into OUTDIR/<stem>.glb, in parallel, and
    /// write OUTDIR/report.jsonl (one JSON line per input); --shard K/N rigs one share
    /// of them, --resume continues an interrupted run.
    #[command(after_help = EXIT_CODES)]
    Batch {
        #[command(flatten)]
        batch: BatchArgs,
        #[command(flatten)]
        rig: RigArgs,
        #[command(flatten)]
        common: Common,
    },
    /// Batch reports: `report merge` joins the reports of a sharded batch into one.
    #[command(after_help = EXIT_CODES)]
    Report {
        #[command(subcommand)]
        cmd: ReportCmd,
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

fn write_json_atomic(path: &Path, v: &serde_json::Value, force: bool) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::Internal(e.to_string()))?;
    batch::write_atomic(path, text.as_bytes(), force)
}

/// The files named on `rig`'s command line.
struct RigFiles<'a> {
    input: &'a Path,
    output: &'a Path,
    skeleton_json: Option<&'a Path>,
    format: Option<FormatArg>,
    motion: Option<&'a Path>,
    clip: Option<&'a str>,
}

/// Wall times of named steps.
type Timings = Vec<(&'static str, f64)>;

/// What `rig` was asked to write.
struct RigJob<'a> {
    input: &'a Path,
    output: &'a Path,
    skeleton_json: Option<&'a Path>,
    format: FormatArg,
    motion: Option<Motion>,
    opts: RigOptions,
    common: &'a Common,
}

impl<'a> RigJob<'a> {
    /// Everything that can be refused without reading the scan is refused here: a
    /// folder as input, a format the output's name contradicts, a .vrm in the input's
    /// frame, a `--debug-dir` that is a file, existing outputs, contradictory directions, a
    /// clip that cannot be read or mapped onto a human.
    fn new(files: RigFiles<'a>, rig: &RigArgs, common: &'a Common) -> Result<Self> {
        let RigFiles {
            input,
            output,
            skeleton_json,
            format,
            motion,
            clip,
        } = files;
        checks::not_a_directory(input)?;
        // Writing over the scan is the first thing to refuse, whatever the name says.
        batch::check_not_input(input, output)?;
        let format = args::output_format(format, output)?;
        if format == FormatArg::Vrm && rig.input_frame() {
            return Err(Error::bad_input(output, pipeline::VRM_FRAME_INPUT_REFUSED));
        }
        pictures::check_debug_dir(common.debug_dir.as_deref())?;
        batch::check_output(input, output, common.force)?;
        if let Some(sj) = skeleton_json {
            batch::check_output(input, sj, common.force)?;
        }
        let mut opts = rig.options(common.params.params()?, input)?;
        if format != FormatArg::Glb && rig.surface_auto() {
            opts.surface = pipeline::SurfaceMode::Points;
        }
        let motion = match motion {
            Some(path) if format != FormatArg::Glb => {
                return Err(Error::bad_input(
                    path,
                    "--motion needs a .glb output (a BVH rest skeleton or a VRM avatar carries no clip)",
                ))
            }
            Some(path) => Some(Motion::read(path, clip)?),
            None => None,
        };
        Ok(RigJob {
            input,
            output,
            skeleton_json,
            format,
            motion,
            opts,
            common,
        })
    }

    /// Writes the debug pictures, the output and the skeleton JSON; returns their wall
    /// times, and a warning about the output when there is one.
    fn write(&self, pb: &ProgressBar, out: &mut RigOutput) -> Result<(Timings, Option<String>)> {
        let (opts, force) = (&self.opts, self.common.force);
        let mut extra = Vec::new();
        if self.common.debug_dir.is_some() || self.skeleton_json.is_some() {
            let seconds = pipeline::keep_skeleton_inside(out);
            extra.push(("skeleton kept inside", seconds));
        }
        let out = &*out;
        if let Some(dir) = &self.common.debug_dir {
            pb.set_message(format!("debug pictures into {}", dir.display()));
            let t = Instant::now();
            batch::write_debug(dir, out, opts)?;
            extra.push(("debug pictures", t.elapsed().as_secs_f64()));
        }
        pb.set_message(format!("writing {}", self.output.display()));
        let t = Instant::now();
        let mut warning = None;
        match self.format {
            FormatArg::Glb => pipeline::write_animated_glb(
                out,
                self.input,
                self.output,
                opts,
                force,
                self.motion.as_ref(),
            )?,
            FormatArg::Bvh => pipeline::write_rig_bvh(out, self.output, opts, force)?,
            FormatArg::Vrm => {
                let rest = pipeline::write_rig_vrm(out, self.input, self.output, opts, force)?;
                warning = rest.warning();
            }
        }
        extra.push(("write output", t.elapsed().as_secs_f64()));
        if let Some(sj) = self.skeleton_json {
            let t = Instant::now();
            write_json_atomic(sj, &pipeline::rig_json(out, opts), force)?;
            extra.push(("write skeleton json", t.elapsed().as_secs_f64()));
        }
        Ok((extra, warning))
    }

    /// The summary line: what was written, joints, vertices, warnings, seconds.
    fn summary(&self, out: &RigOutput, warnings: usize, seconds: f64) -> String {
        let mut files = vec![self.output.display().to_string()];
        files.extend(self.skeleton_json.map(|p| p.display().to_string()));
        if let Some(dir) = &self.common.debug_dir {
            files.push(format!("pictures in {}", dir.display()));
        }
        let last = files.pop().unwrap_or_default();
        let wrote = if files.is_empty() {
            last
        } else {
            format!("{} and {last}", files.join(", "))
        };
        let mut facts = vec![count(out.rig.joints.len(), "joint", "joints")];
        if self.format != FormatArg::Bvh {
            let n = out.geometry.positions.len();
            facts.push(match out.surface_from {
                Some(points) => format!(
                    "{} (a closed surface over {})",
                    count(n, "vertex", "vertices"),
                    count(points, "point", "points")
                ),
                None => count(n, "vertex", "vertices"),
            });
        }
        if let Some(m) = &self.motion {
            let frames = count(m.clip.frames.len(), "frame", "frames");
            facts.push(format!("clip {} ({frames})", m.clip.name));
        }
        facts.push(count(warnings, "warning", "warnings"));
        format!("wrote {wrote} — {}, {seconds:.1} s", facts.join(", "))
    }
}

fn rig_cmd(ui: &Ui, files: RigFiles, rig: &RigArgs, common: &Common) -> Result<()> {
    let start = Instant::now();
    let input = files.input;
    let job = RigJob::new(files, rig, common)?;
    let pb = ui.spinner();
    pb.set_message(format!(
        "{}: reading, slicing, rigging, weighting",
        file_name(input)
    ));
    let t = Instant::now();
    let out = pipeline::rig_file(input, &job.opts);
    let rig_seconds = t.elapsed().as_secs_f64();
    let mut out = out.map_err(|e| {
        pb.finish_and_clear();
        debug_after_failure(common, input, None, e)
    })?;
    // Refused or warned about before anything is written.
    let front = checks::given_front(&out, &job.opts, rig.front.as_deref().unwrap_or(""))
        .inspect_err(|_| pb.finish_and_clear())?;
    let unit = (job.format == FormatArg::Glb)
        .then(|| checks::frame_unit(&out, &job.opts))
        .flatten();
    let extra = job.write(&pb, &mut out);
    pb.finish_and_clear();
    let (extra, rest) = extra?;
    for w in out
        .appearance
        .warnings
        .iter()
        .chain(&front)
        .chain(&unit)
        .chain(&rest)
    {
        ui.warn(input, w);
    }
    if !out.check.passed() {
        let why = out.check.reason();
        ui.warn(
            input,
            &format!("written with failed self-checks (--allow-doubtful): {why}"),
        );
    }
    if ui.verbose {
        let t = batch::rig_timings(&out, rig_seconds, &extra);
        eprintln!("{}", ui::timings(input, &t, start.elapsed().as_secs_f64()));
    }
    ui.summary(&job.summary(&out, ui.warnings(), start.elapsed().as_secs_f64()));
    Ok(())
}

fn skeleton_cmd(ui: &Ui, input: &Path, output: &Path, common: &Common) -> Result<()> {
    let start = Instant::now();
    pictures::check_debug_dir(common.debug_dir.as_deref())?;
    batch::check_output(input, output, common.force)?;
    let pb = ui.spinner();
    pb.set_message(format!("{}: reading", file_name(input)));
    let result = (|| {
        let t = Instant::now();
        let g = slicerig::io::load(input)?;
        let read = t.elapsed().as_secs_f64();
        pb.set_message(format!("{}: slicing", file_name(input)));
        let (pts, r) = pipeline::skeleton_of(input, &g, &common.params.params()?)
            .map_err(|e| debug_after_failure(common, input, Some(&g), e))?;
        if let Some(dir) = &common.debug_dir {
            pb.set_message(format!("debug pictures into {}", dir.display()));
            slicerig::debug::write_skeleton_stages(dir, &pts, &r)
                .map_err(|e| Error::output(dir, e.to_string()))?;
        }
        pb.set_message(format!("writing {}", output.display()));
        write_json_atomic(output, &pipeline::skeleton_json(&r, input), common.force)?;
        let mut t: Vec<(String, f64)> = vec![("read".into(), read)];
        t.extend(r.stages.timings.iter().map(|(s, v)| (s.to_string(), *v)));
        Ok((t, r))
    })();
    pb.finish_and_clear();
    let (t, r) = result?;
    let seconds = start.elapsed().as_secs_f64();
    if ui.verbose {
        eprintln!("{}", ui::timings(input, &t, seconds));
    }
    let sk = &r.skeleton;
    let nodes = sk.degree().iter().filter(|&&d| d > 0).count();
    ui.summary(&format!(
        "wrote {} — a skeleton of {} in {}, unit {}, {seconds:.1} s",
        output.display(),
        count(nodes, "node", "nodes"),
        count(sk.chains().len(), "chain", "chains"),
        r.unit
    ));
    Ok(())
}

fn run(cli: Cli) -> Result<i32> {
    let ui = Ui::new(cli.quiet, cli.verbose);
    match &cli.cmd {
        Cmd::Skeleton {
            input,
            output,
            common,
        } => skeleton_cmd(&ui, input, output, common).map(|_| 0),
        Cmd::Rig {
            input,
            output,
            skeleton_json,
            format,
            motion,
            clip,
            rig,
            common,
        } => {
            let files = RigFiles {
                input,
                output,
                skeleton_json: skeleton_json.as_deref(),
                format: *format,
                motion: motion.as_deref(),
                clip: clip.as_deref(),
            };
            rig_cmd(&ui, files, rig, common).map(|_| 0)
        }
        Cmd::Animate {
            rig,
            clip,
            clip_name,
            output,
            force,
        } => animate_cmd(&ui, [rig, clip, output], clip_name.as_deref(), *force).map(|_| 0),
        Cmd::Batch { batch, rig, common } => cli::batch::batch_cmd(&ui, batch, rig, common),
        Cmd::Report { cmd } => cli::batch::report_cmd(&ui, cmd),
        Cmd::Inspect {
            input,
            json,
            params,
        } => cli::inspect::inspect_cmd(input, *json, params).map(|_| 0),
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

/// `animate`: a rig already written, a clip retargeted onto it, a new glb.
fn animate_cmd(
    ui: &Ui,
    [rig, clip, output]: [&PathBuf; 3],
    name: Option<&str>,
    force: bool,
) -> Result<()> {
    let start = Instant::now();
    checks::not_a_directory(rig)?;
    batch::check_not_input(rig, output)?;
    batch::check_not_input(clip, output)?;
    if !output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("glb"))
    {
        return Err(Error::bad_input(output, "-o must end in .glb"));
    }
    batch::check_output(rig, output, force)?;
    let motion = Motion::read(clip, name)?;
    if ui.verbose {
        for line in motion.map.describe(&motion.clip) {
            eprintln!("{}: {line}", file_name(clip));
        }
    }
    let bytes = slicerig::io::read_file(rig)?;
    let glb = slicerig::export::with_animation(&bytes, &motion)
        .map_err(|why| Error::bad_input(rig, format!("cannot animate this rig: {why}")))?;
    slicerig::export::write_atomic(output, &glb, force)?;
    let frames = motion.clip.frames.len();
    ui.summary(&format!(
        "wrote {} — {} of {:.1} s retargeted, {:.1} s",
        output.display(),
        count(frames, "frame", "frames"),
        motion.clip.duration(),
        start.elapsed().as_secs_f64()
    ));
    Ok(())
}

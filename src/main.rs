//! The `slicerig` command line: a thin layer over the library.

use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;
use slicerig::error::{Error, Result};
use slicerig::humanoid::Naming;
use slicerig::pipeline::{self, OutFrame, RigOptions};
use slicerig::skeleton::SkeletonParams;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "slicerig",
    version,
    about = "A scan of a human in, a rigged glTF character out."
)]
#[command(after_help = "Exit codes: 0 done, 2 bad input, 1 internal or output error.")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Extract the curve skeleton and write it as JSON.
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
    Rig {
        /// Scan: .ply, .obj, .glb/.gltf, .xyz/.pts/.csv/.txt
        input: PathBuf,
        /// Output .glb file.
        #[arg(short, long)]
        output: PathBuf,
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
        /// Also write the rig's joints (parents, head, tail) as JSON.
        #[arg(long)]
        skeleton_json: Option<PathBuf>,
        #[command(flatten)]
        common: Common,
    },
}

#[derive(Args)]
struct Common {
    /// Write a PNG of every stage (slices, centres, skeleton lines, skeleton) here.
    #[arg(long)]
    debug_dir: Option<PathBuf>,
    /// Replace an existing output file.
    #[arg(long)]
    force: bool,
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

impl Common {
    fn params(&self) -> SkeletonParams {
        SkeletonParams {
            layers: self.layers.clamp(8, 1000),
            grid_cells: self.grid_cells.clamp(16, 1024),
            search_step: self.search_step.clamp(1e-4, 1.0),
            interpolation_points: self.interpolation_points.min(100),
        }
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

/// Refuses to write over the input, or over an existing file without --force.
fn check_output(input: &Path, output: &Path, force: bool) -> Result<()> {
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize()) {
        if a == b {
            return Err(Error::output(
                output,
                "is the input file; choose another output",
            ));
        }
    }
    if output.exists() && !force {
        return Err(Error::output(
            output,
            "already exists; pass --force to replace it",
        ));
    }
    Ok(())
}

fn write_json_atomic(path: &Path, v: &serde_json::Value, force: bool) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::Internal(e.to_string()))?;
    if path.exists() && !force {
        return Err(Error::output(
            path,
            "already exists; pass --force to replace it",
        ));
    }
    let tmp = path.with_extension(format!("json.tmp{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(|e| Error::output(path, e.to_string()))?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::output(path, e.to_string())
    })
}

fn run(cli: Cli) -> Result<()> {
    match cli.cmd {
        Cmd::Skeleton {
            input,
            output,
            common,
        } => {
            check_output(&input, &output, common.force)?;
            let g = slicerig::io::load(&input)?;
            let (pts, r) = pipeline::skeleton_of(&input, &g, &common.params())?;
            if let Some(dir) = &common.debug_dir {
                slicerig::debug::write_skeleton_stages(dir, &pts, &r)
                    .map_err(|e| Error::output(dir, e.to_string()))?;
            }
            write_json_atomic(&output, &pipeline::skeleton_json(&r, &input), common.force)
        }
        Cmd::Rig {
            input,
            output,
            naming,
            frame,
            up,
            front,
            skeleton_json,
            common,
        } => {
            check_output(&input, &output, common.force)?;
            if let Some(sj) = &skeleton_json {
                check_output(&input, sj, common.force)?;
            }
            let bad = |m: String| Error::bad_input(&input, m);
            let opts = RigOptions {
                params: common.params(),
                naming: match naming {
                    NamingArg::Vrm => Naming::Vrm,
                    NamingArg::Mixamo => Naming::Mixamo { prefix: false },
                    NamingArg::MixamoPrefix => Naming::Mixamo { prefix: true },
                    NamingArg::Blender => Naming::Blender,
                },
                frame: match frame {
                    FrameArg::Gltf => OutFrame::Gltf,
                    FrameArg::Input => OutFrame::Input,
                },
                up: up.as_deref().map(parse_dir).transpose().map_err(bad)?,
                front: front
                    .as_deref()
                    .map(parse_dir)
                    .transpose()
                    .map_err(|m| Error::bad_input(&input, m))?,
            };
            let out = pipeline::rig_file(&input, &opts)?;
            if let Some(dir) = &common.debug_dir {
                slicerig::debug::write_skeleton_stages(dir, &out.slicing_points, &out.skeleton)
                    .and_then(|_| {
                        slicerig::debug::write_rig(dir, &out.slicing_points, &out.rig, &opts.naming)
                    })
                    .map_err(|e| Error::output(dir, e.to_string()))?;
            }
            pipeline::write_rig_glb(&out, &input, &output, &opts, common.force)?;
            if let Some(sj) = &skeleton_json {
                write_json_atomic(sj, &pipeline::rig_json(&out, &opts), common.force)?;
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slicerig: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

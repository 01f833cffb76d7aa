//! The flags `rig`, `skeleton`, `batch` and `inspect` share, and what they mean as
//! library options. Contradictory flags are refused here, before any file is read.

use clap::{Args, ValueEnum};
use glam::Vec3;
use slicerig::error::{Error, Result};
use slicerig::pipeline::{OutFrame, RigOptions, SurfaceMode};
use slicerig::rig::Naming;
use slicerig::skeleton::slice::Slicing;
use slicerig::skeleton::SkeletonParams;
use std::path::{Path, PathBuf};

/// How the rig is named and framed.
#[derive(Args)]
pub struct RigArgs {
    /// Joint names: vrm (VRM 1.0 humanoid), mixamo, mixamo-prefix (mixamorig:Hips), blender (upper_arm.L).
    #[arg(long, value_enum, default_value_t = NamingArg::Vrm)]
    naming: NamingArg,
    /// Output frame: gltf (+Y up, +Z front, metres, feet on y = 0) or input (the scan's own
    /// coordinates; not for a .vrm, which is always in VRM's frame, gltf).
    #[arg(long, value_enum, default_value_t = FrameArg::Gltf)]
    frame: FrameArg,
    /// The body's up direction in the input, overriding the guess: x, -y, +z or "0,1,0".
    #[arg(long, allow_hyphen_values = true)]
    pub up: Option<String>,
    /// The direction the body faces in the input, overriding the guess.
    #[arg(long, allow_hyphen_values = true)]
    pub front: Option<String>,
    /// Write a rig that fails its self-check anyway, with the failed checks in the glb's
    /// extras, the skeleton JSON and the batch report (status "doubtful").
    #[arg(long)]
    allow_doubtful: bool,
    /// A point cloud's output: mesh (a closed surface built from the points, skinned like
    /// a mesh input), points (the cloud itself, skinned), or auto: mesh for a .glb, points
    /// for a .vrm (turning its arms into the T-pose would stretch the surface where it
    /// spans an armpit) and a .bvh (no surface). Mesh inputs keep their own vertices.
    #[arg(long, value_enum, default_value_t = SurfaceArg::Auto)]
    surface: SurfaceArg,
    /// At most this many triangles in the surface built over a cloud (shortest edges
    /// collapsed first); 0 keeps every triangle the surface is drawn with.
    #[arg(long, default_value_t = DEFAULT_FACES)]
    faces: usize,
}

/// The surface's default size: enough for a body's shape at a scan's detail, small
/// enough for a game engine's character.
const DEFAULT_FACES: usize = 30_000;

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SurfaceArg {
    Auto,
    Mesh,
    Points,
}

#[derive(Args)]
pub struct Common {
    /// Write a PNG of every stage (slices, centres, skeleton lines, skeleton) here
    /// (batch: into DIR/<stem>/).
    #[arg(long)]
    pub debug_dir: Option<PathBuf>,
    /// Replace an existing output file.
    #[arg(long)]
    pub force: bool,
    #[command(flatten)]
    pub params: ParamArgs,
}

/// The skeleton's parameters.
#[derive(Args)]
pub struct ParamArgs {
    /// What the layers follow: geodesic (slicerig's: level sets of the distance inside
    /// the body from the torso, any pose) or horizontal (the paper's method as written:
    /// horizontal slices along the main trend, its steps only; see the README).
    #[arg(long, value_enum, default_value_t = SlicingArg::Geodesic)]
    slicing: SlicingArg,
    /// Layers across the body's extent (m_layerTotal of eq. 2); default 64, or 30 with
    /// --slicing horizontal (the paper's Table 3: 22-45).
    #[arg(long)]
    layers: Option<usize>,
    /// Grid cells across the body's extent (grid size μ = extent / cells); default 128.
    #[arg(long)]
    grid_cells: Option<usize>,
    /// The paper's grid size μ in metres (its Table 3: 0.015-0.03), --slicing horizontal
    /// only; its default there is 0.02.
    #[arg(long)]
    grid_size: Option<f32>,
    /// Search step ξ of the connection rule, as a fraction of the extent.
    #[arg(long, default_value_t = SkeletonParams::default().search_step)]
    search_step: f32,
    /// Interpolation points per joining line (centralisation, Table 2; the paper's
    /// Table 3: 5-9).
    #[arg(long, default_value_t = SkeletonParams::default().interpolation_points)]
    interpolation_points: usize,
    /// Most points the skeleton is read from: a bigger cloud is subsampled for it, at
    /// random (the same points every run); the skin weights still cover every point.
    #[arg(long, default_value_t = SkeletonParams::default().max_points)]
    max_points: usize,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SlicingArg {
    Geodesic,
    Horizontal,
}

/// The horizontal mode's defaults: inside the paper's Table 3 (m_layerTotal 22-45,
/// μ 0.015-0.03 m).
const PAPER_LAYERS: usize = 30;
const PAPER_GRID_SIZE: f32 = 0.02;

impl ParamArgs {
    /// The parameters; `--grid-size` with `--grid-cells`, outside (0, 1] m, or with the
    /// geodesic slicing is refused.
    pub fn params(&self) -> Result<SkeletonParams> {
        let d = SkeletonParams::default();
        let horizontal = self.slicing == SlicingArg::Horizontal;
        if let Some(mu) = self.grid_size {
            if !horizontal {
                return Err(Error::bad_input(
                    "--grid-size",
                    "is the paper's grid size in metres, for --slicing horizontal; the geodesic slicing takes --grid-cells",
                ));
            }
            if self.grid_cells.is_some() {
                return Err(Error::bad_input(
                    "--grid-size",
                    "and --grid-cells both set the grid: give one",
                ));
            }
            if !(mu > 0.0 && mu <= 1.0) {
                return Err(Error::bad_input(
                    "--grid-size",
                    format!("{mu}: a grid size in metres must lie in (0, 1]"),
                ));
            }
        }
        let grid_size = match (horizontal, self.grid_size, self.grid_cells) {
            (true, Some(mu), _) => Some(mu),
            (true, None, None) => Some(PAPER_GRID_SIZE),
            _ => None,
        };
        let default_layers = if horizontal { PAPER_LAYERS } else { d.layers };
        Ok(SkeletonParams {
            layers: self.layers.unwrap_or(default_layers).clamp(8, 1000),
            grid_cells: self.grid_cells.unwrap_or(d.grid_cells).clamp(16, 1024),
            search_step: self.search_step.clamp(1e-4, 1.0),
            interpolation_points: self.interpolation_points.min(100),
            up: None,
            max_points: self.max_points.max(1000),
            slicing: if horizontal {
                Slicing::Horizontal
            } else {
                Slicing::Geodesic
            },
            grid_size,
        })
    }
}

/// A given front this close to the given up (|cos| above it, under 60° apart) leaves no
/// side to tell left from right by.
const MAX_UP_FRONT_COS: f32 = 0.5;

impl RigArgs {
    /// Whether `--surface` was left to the output's format.
    pub fn surface_auto(&self) -> bool {
        self.surface == SurfaceArg::Auto
    }

    /// Whether `--frame input` was asked for (a .vrm refuses it).
    pub fn input_frame(&self) -> bool {
        matches!(self.frame, FrameArg::Input)
    }

    /// The rig options; a bad direction is reported against `blame` (the input file,
    /// or the flag for a batch), a front too near the up against the `--front` flag.
    pub fn options(&self, params: SkeletonParams, blame: &Path) -> Result<RigOptions> {
        let dir = |s: &Option<String>| {
            s.as_deref()
                .map(parse_dir)
                .transpose()
                .map_err(|m| Error::bad_input(blame, m))
        };
        let up = dir(&self.up)?;
        let front = dir(&self.front)?;
        if let (Some(u), Some(f), Some(us), Some(fs)) = (up, front, &self.up, &self.front) {
            let cos = u.dot(f);
            if cos.abs() > MAX_UP_FRONT_COS {
                return Err(Error::bad_input(
                    format!("--front {fs}"),
                    format!(
                        "{:.0}° from --up {us}: the front must be at least 60° from the up (|cos| ≤ {MAX_UP_FRONT_COS}) to tell left from right",
                        cos.clamp(-1.0, 1.0).acos().to_degrees()
                    ),
                ));
            }
        }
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
            front,
            allow_doubtful: self.allow_doubtful,
            surface: match self.surface {
                SurfaceArg::Auto | SurfaceArg::Mesh => SurfaceMode::Mesh,
                SurfaceArg::Points => SurfaceMode::Points,
            },
            faces: (self.faces > 0).then_some(self.faces),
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

/// The output format of `rig`.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FormatArg {
    /// The skinned mesh and its joints (binary glTF).
    Glb,
    /// The rest skeleton.
    Bvh,
    /// A VRM 1.0 avatar: the glb with the VRMC_vrm extension, in VRM's T-pose.
    Vrm,
}

impl FormatArg {
    fn extension(self) -> &'static str {
        match self {
            FormatArg::Glb => "glb",
            FormatArg::Bvh => "bvh",
            FormatArg::Vrm => "vrm",
        }
    }
}

/// What `rig` writes into `output`: `--format` when given, else the extension. A
/// `--format` the extension contradicts, or an extension that names neither format, is
/// refused (a BVH text in a .glb, a glb in a .txt would only confuse the next tool).
pub fn output_format(explicit: Option<FormatArg>, output: &Path) -> Result<FormatArg> {
    let ext = output
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let by_ext = [FormatArg::Glb, FormatArg::Bvh, FormatArg::Vrm]
        .into_iter()
        .find(|f| f.extension() == ext);
    match (explicit, by_ext) {
        (Some(f), Some(e)) if f == e => Ok(f),
        (None, Some(e)) => Ok(e),
        (Some(f), _) => Err(Error::bad_input(
            output,
            format!(
                "--format {0} contradicts the file's extension: name it .{0} (the format follows the extension when --format is not given)",
                f.extension()
            ),
        )),
        (None, None) => Err(Error::bad_input(
            output,
            "-o must end in .glb (the skinned mesh), .vrm (a VRM 1.0 avatar) or .bvh (the rest skeleton): the format follows the extension",
        )),
    }
}

pub fn parse_dir(s: &str) -> std::result::Result<Vec3, String> {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_format_follows_the_extension_and_a_contradiction_is_refused() {
        let f = |e: Option<FormatArg>, p: &str| output_format(e, Path::new(p)).ok();
        assert!(f(None, "a.glb") == Some(FormatArg::Glb));
        assert!(f(None, "a.BVH") == Some(FormatArg::Bvh));
        assert!(f(Some(FormatArg::Bvh), "a.bvh") == Some(FormatArg::Bvh));
        assert!(f(Some(FormatArg::Bvh), "a.glb").is_none());
        assert!(f(Some(FormatArg::Glb), "a.txt").is_none());
        assert!(f(None, "a.txt").is_none());
        assert!(f(None, "noext").is_none());
        assert!(f(None, "a.vrm") == Some(FormatArg::Vrm));
        assert!(f(Some(FormatArg::Vrm), "a.VRM") == Some(FormatArg::Vrm));
        assert!(f(Some(FormatArg::Vrm), "a.glb").is_none());
    }
}

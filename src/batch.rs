//! Rigging many scans at once: which files a `DIR` or `GLOB` names, one rig per file on
//! a thread pool of its own, a record per file (status, exit class, stage timings,
//! confidences), the JSON-lines report and the summary table.
//!
//! A file that cannot be rigged never stops the others: its record carries the error.
//! A file of a folder or a glob that is not a scan by its extension is not read: it
//! gets a record of its own, status `skipped`, with the reason.
//! Progress is the caller's business — [`run`] calls back once per finished file.
//!
//! For libraries beyond one machine: [`shard`] splits the inputs between N jobs by
//! name, [`resume`] keeps the report up to date as inputs finish and lets a later run
//! keep what is done, [`merge`] joins the shards' reports.

pub mod merge;
pub mod resume;
pub mod shard;

pub use shard::Shard;

use crate::error::{Error, Result};
use crate::pipeline::{self, RigOptions};
use rayon::prelude::*;
use std::ffi::OsString;
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// File extensions (any case) a folder or a glob is searched for.
pub const SCAN_EXTENSIONS: [&str; 8] = ["ply", "obj", "glb", "gltf", "xyz", "pts", "csv", "txt"];

/// True when the file name ends in one of [`SCAN_EXTENSIONS`].
pub fn is_scan(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| SCAN_EXTENSIONS.iter().any(|s| e.eq_ignore_ascii_case(s)))
}

/// Shell-style matching of one file name: `*` is any run of characters (none
/// included), `?` exactly one; everything else stands for itself, case included.
pub fn glob_match(pattern: &str, name: &str) -> bool {
    let p: Vec<char> = pattern.chars().collect();
    let n: Vec<char> = name.chars().collect();
    let (mut i, mut j) = (0usize, 0usize);
    // Where the last `*` was, and the name position it is currently taken to end at.
    let mut star: Option<(usize, usize)> = None;
    while j < n.len() {
        match p.get(i) {
            Some('*') => {
                star = Some((i, j));
                i += 1;
            }
            Some(&c) if c == '?' || c == n[j] => {
                i += 1;
                j += 1;
            }
            _ => match star {
                // Let the last `*` swallow one more character and retry from there.
                Some((si, sj)) => {
                    star = Some((si, sj + 1));
                    i = si + 1;
                    j = sj + 1;
                }
                None => return false,
            },
        }
    }
    p[i..].iter().all(|&c| c == '*')
}

fn has_wildcard(s: &str) -> bool {
    s.contains('*') || s.contains('?')
}

fn is_hidden(name: &str) -> bool {
    name.starts_with('.')
}

/// Why a file of a folder or a glob is not rigged: a folder (not searched), or an
/// extension that names no format slicerig reads.
pub fn skip_reason(path: &Path) -> String {
    if path.is_dir() {
        return "a folder: batch does not look into subfolders (name it to rig its scans)".into();
    }
    let ext = match path.extension() {
        Some(e) => format!(".{}", e.to_string_lossy()),
        None => "none".into(),
    };
    format!(
        "not a scan file by its extension ({ext}): slicerig reads {}",
        SCAN_EXTENSIONS.join(", ")
    )
}

/// The sorted entries of `dir` whose names satisfy `keep` (hidden ones left out): the
/// scan files, and the others (files of other types, folders).
fn scan_files(dir: &Path, keep: impl Fn(&str) -> bool) -> Result<(Vec<PathBuf>, Vec<PathBuf>)> {
    let entries =
        fs::read_dir(dir).map_err(|e| Error::bad_input(dir, format!("cannot list: {e}")))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| {
            let name = e.file_name();
            let name = name.to_string_lossy();
            keep(&name) && (e.path().is_file() || e.path().is_dir())
        })
        .map(|e| e.path())
        .collect();
    files.sort();
    Ok(files.into_iter().partition(|f| f.is_file() && is_scan(f)))
}

/// What the command line named: the files in order, the files of its folders and globs
/// that are not scans (with the reason), and one note per argument that named nothing
/// (a folder without scans, a glob matching none).
pub struct Inputs {
    pub files: Vec<PathBuf>,
    pub skipped: Vec<(PathBuf, String)>,
    pub notes: Vec<String>,
}

/// Expands each argument: a folder gives its scan files (not its subfolders), a path
/// whose file-name part has `*` or `?` gives the matching scan files of its folder,
/// and anything else is taken as one file (a missing one fails when it is read, so it
/// is reported like any other bad input). Files named twice are kept once.
pub fn collect_inputs(args: &[PathBuf]) -> Result<Inputs> {
    let mut files: Vec<PathBuf> = Vec::new();
    let mut skipped = Vec::new();
    let mut notes = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for arg in args {
        let name = arg
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let (found, others) = if arg.is_dir() {
            scan_files(arg, |n| !is_hidden(n))?
        } else if has_wildcard(&name) {
            let dir = match arg.parent() {
                Some(p) if !p.as_os_str().is_empty() => p,
                _ => Path::new("."),
            };
            if has_wildcard(&dir.to_string_lossy()) {
                return Err(Error::bad_input(
                    arg,
                    "wildcards (* and ?) work only in the file name, not in folder names",
                ));
            }
            if !dir.is_dir() {
                return Err(Error::bad_input(arg, "the folder does not exist"));
            }
            let dotted = is_hidden(&name);
            scan_files(dir, |n| (dotted || !is_hidden(n)) && glob_match(&name, n))?
        } else {
            (vec![arg.clone()], Vec::new())
        };
        if found.is_empty() {
            notes.push(format!(
                "{}: no scan files ({})",
                arg.display(),
                SCAN_EXTENSIONS.join(", ")
            ));
        }
        for f in found {
            let key = f.canonicalize().unwrap_or_else(|_| f.clone());
            if seen.insert(key) {
                files.push(f);
            }
        }
        for f in others {
            let key = f.canonicalize().unwrap_or_else(|_| f.clone());
            if seen.insert(key) {
                let why = skip_reason(&f);
                skipped.push((f, why));
            }
        }
    }
    Ok(Inputs {
        files,
        skipped,
        notes,
    })
}

/// `OUTDIR/<stem>.glb`.
pub fn output_for(input: &Path, out_dir: &Path) -> PathBuf {
    let mut name: OsString = input
        .file_stem()
        .map(|s| s.to_os_string())
        .unwrap_or_else(|| "scan".into());
    name.push(".glb");
    out_dir.join(name)
}

/// Refuses to write over the input.
pub fn check_not_input(input: &Path, output: &Path) -> Result<()> {
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize()) {
        if a == b {
            return Err(Error::output(
                output,
                "is the input file; choose another output",
            ));
        }
    }
    Ok(())
}

/// Refuses to write over the input, or over an existing file without `force`.
pub fn check_output(input: &Path, output: &Path, force: bool) -> Result<()> {
    check_not_input(input, output)?;
    if fs::symlink_metadata(output).is_ok() && !force {
        return Err(Error::output(
            output,
            "already exists; pass --force to replace it",
        ));
    }
    Ok(())
}

/// Writes `bytes` atomically; see [`crate::export::write_atomic`].
pub use crate::export::write_atomic;

/// Seconds per named step of one rig, in the order they ran.
pub type Timings = Vec<(String, f64)>;

/// The step timings of a finished rig (the pipeline's own, from reading the file to the
/// weights), what of `rig_seconds` — the wall time of `pipeline::rig_file` — no step
/// timed, and the caller's `extra` wall times.
pub fn rig_timings(out: &pipeline::RigOutput, rig_seconds: f64, extra: &[(&str, f64)]) -> Timings {
    let mut t = out.timings.clone();
    let counted: f64 = t.iter().map(|(_, v)| v).sum();
    // What no step timed: the body frame's and the output's bookkeeping between them.
    t.push(("other".into(), (rig_seconds - counted).max(0.0)));
    t.extend(extra.iter().map(|(s, v)| (s.to_string(), *v)));
    t
}

/// The outcome of one input.
pub struct Record {
    pub input: PathBuf,
    /// Where the glb was written (`None` when nothing was).
    pub output: Option<PathBuf>,
    pub error: Option<Error>,
    /// Wall time for this input.
    pub seconds: f64,
    pub timings: Timings,
    pub front_confidence: Option<f32>,
    /// Joint name (in the chosen naming) and confidence, in rig order.
    pub joint_confidence: Vec<(String, f32)>,
    /// The rig's confidence from its self-check (0 to 1).
    pub confidence: Option<f32>,
    /// The self-checks the written rig failed (only with `--allow-doubtful`).
    pub failed_checks: Vec<String>,
    /// Why the file was not read (not a scan by its extension).
    pub skipped: Option<String>,
    /// What of the scan's look could not be kept (a missing texture); in the report only
    /// when there is any.
    pub warnings: Vec<String>,
    /// The line of an earlier run's report this input keeps (`--resume`).
    pub kept: Option<serde_json::Value>,
}

impl Record {
    /// A record with nothing done yet.
    fn new(input: &Path) -> Self {
        Record {
            input: input.to_path_buf(),
            output: None,
            error: None,
            seconds: 0.0,
            timings: Vec::new(),
            front_confidence: None,
            joint_confidence: Vec::new(),
            confidence: None,
            failed_checks: Vec::new(),
            skipped: None,
            warnings: Vec::new(),
            kept: None,
        }
    }
    /// The record of an input whose line of an earlier report is kept as it was.
    pub fn resumed(input: &Path, line: &serde_json::Value) -> Self {
        let failed = line["failed_checks"].as_array().into_iter().flatten();
        Record {
            output: line["output"].as_str().map(PathBuf::from),
            failed_checks: failed
                .filter_map(|c| c.as_str().map(String::from))
                .collect(),
            kept: Some(line.clone()),
            ..Record::new(input)
        }
    }
    /// The record of a file left out, and why.
    pub fn skipped(input: &Path, why: &str) -> Self {
        Record {
            skipped: Some(why.to_string()),
            ..Record::new(input)
        }
    }
    /// Rigged (and written).
    pub fn ok(&self) -> bool {
        self.error.is_none() && self.skipped.is_none()
    }
    /// "ok", "doubtful" (written with failed self-checks), "error" or "skipped".
    pub fn status(&self) -> &'static str {
        if let Some(line) = &self.kept {
            return if line["status"] == "doubtful" {
                "doubtful"
            } else {
                "ok"
            };
        }
        if self.skipped.is_some() {
            return "skipped";
        }
        match (self.ok(), self.failed_checks.is_empty()) {
            (false, _) => "error",
            (true, false) => "doubtful",
            (true, true) => "ok",
        }
    }
    /// 0 done, 2 bad input, 1 internal or output error.
    pub fn exit_class(&self) -> i32 {
        self.error.as_ref().map_or(0, Error::exit_code)
    }
    /// The error without the input's path in front (the record names the input).
    pub fn short_error(&self) -> Option<String> {
        self.error.as_ref().map(|e| match e {
            Error::BadInput { path, msg } if Path::new(path) == self.input => msg.clone(),
            e => e.to_string(),
        })
    }
    /// One line of the report (seconds to the microsecond, confidences to 1e-4); a
    /// skipped file's line adds its `reason`; a kept line is as it was, with
    /// `"resumed": true`.
    pub fn to_json(&self) -> serde_json::Value {
        if let Some(line) = &self.kept {
            let mut line = line.clone();
            if let Some(obj) = line.as_object_mut() {
                obj.insert("resumed".into(), true.into());
            }
            return line;
        }
        let round = |x: f64, scale: f64| (x * scale).round() / scale;
        let timings: Vec<serde_json::Value> = self
            .timings
            .iter()
            .map(|(s, v)| serde_json::json!({"stage": s, "seconds": round(*v, 1e6)}))
            .collect();
        let joints: serde_json::Map<String, serde_json::Value> = self
            .joint_confidence
            .iter()
            .map(|(n, c)| (n.clone(), serde_json::json!(round(*c as f64, 1e4))))
            .collect();
        let mut line = serde_json::json!({
            "input": self.input.display().to_string(),
            "output": self.output.as_ref().map(|o| o.display().to_string()),
            "status": self.status(),
            "confidence": self.confidence.map(|c| round(c as f64, 1e4)),
            "failed_checks": self.failed_checks,
            "error": self.error.as_ref().map(|e| e.to_string()),
            "exit_class": self.exit_class(),
            "seconds": round(self.seconds, 1e6),
            "timings": timings,
            "front_confidence": self.front_confidence.map(|c| round(c as f64, 1e4)),
            "joint_confidence": if self.ok() { serde_json::Value::Object(joints) } else { serde_json::Value::Null },
        });
        if let Some(why) = &self.skipped {
            line["reason"] = why.clone().into();
        }
        if !self.warnings.is_empty() {
            line["warnings"] = self.warnings.clone().into();
        }
        line
    }
}

/// How to rig each input of a batch.
pub struct BatchOptions<'a> {
    pub rig: &'a RigOptions,
    pub out_dir: &'a Path,
    /// Replace existing outputs.
    pub force: bool,
    /// Debug pictures of input `x.ply` go to `debug_dir/x/`.
    pub debug_dir: Option<&'a Path>,
    /// Worker threads; 0 means one per available core.
    pub threads: usize,
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Rigs one input into `output`. Never panics: a panic inside the pipeline becomes an
/// internal error of this input.
pub fn rig_one(input: &Path, output: &Path, opts: &BatchOptions) -> Record {
    let start = Instant::now();
    let mut rec = Record::new(input);
    let work = || -> Result<()> {
        check_output(input, output, opts.force)?;
        let t = Instant::now();
        let mut out = pipeline::rig_file(input, opts.rig)?;
        let rig_seconds = t.elapsed().as_secs_f64();
        let mut extra = Vec::new();
        if let Some(dir) = opts.debug_dir {
            extra.push((
                "skeleton kept inside",
                pipeline::keep_skeleton_inside(&mut out),
            ));
            let t = Instant::now();
            let stem = input.file_stem().unwrap_or_else(|| "scan".as_ref());
            let dir = dir.join(stem);
            write_debug(&dir, &out, opts.rig)?;
            extra.push(("debug pictures", t.elapsed().as_secs_f64()));
        }
        let t = Instant::now();
        pipeline::write_rig_glb(&out, input, output, opts.rig, opts.force)?;
        extra.push(("write glb", t.elapsed().as_secs_f64()));
        rec.timings = rig_timings(&out, rig_seconds, &extra);
        rec.front_confidence = Some(out.skeleton.front_confidence);
        rec.joint_confidence = out
            .rig
            .joints
            .iter()
            .map(|j| (opts.rig.naming.name(j.bone), j.confidence))
            .collect();
        rec.confidence = Some(out.check.confidence);
        rec.failed_checks = out.check.failed().map(|c| c.name.to_string()).collect();
        rec.warnings = out.appearance.warnings.clone();
        rec.output = Some(output.to_path_buf());
        Ok(())
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work))
        .unwrap_or_else(|p| Err(Error::Internal(format!("panicked: {}", panic_message(&*p)))));
    if let Err(e) = result {
        rec.error = Some(e);
        rec.output = None;
        rec.timings.clear();
        rec.joint_confidence.clear();
        rec.front_confidence = None;
        rec.confidence = None;
        rec.failed_checks.clear();
    }
    rec.seconds = start.elapsed().as_secs_f64();
    rec
}

/// The debug pictures of one rig (the stages, the rig, the limbs' radius profiles).
pub fn write_debug(dir: &Path, out: &pipeline::RigOutput, opts: &RigOptions) -> Result<()> {
    crate::debug::write_skeleton_stages(dir, &out.slicing_points, &out.skeleton)
        .and_then(|_| crate::debug::write_rig(dir, &out.slicing_points, &out.rig, &opts.naming))
        .and_then(|_| {
            crate::debug::write_profiles(dir, &out.skeleton.skeleton, &out.rig, &opts.naming)
        })
        .and_then(|_| match out.surface_from {
            Some(_) => {
                crate::debug::write_surface(dir, &out.slicing_points, &out.geometry, &out.rig)
            }
            None => Ok(()),
        })
        .map_err(|e| Error::output(dir, e.to_string()))
}

/// For each input, the earlier input whose output name it repeats (`None` when the
/// name is its own): the first input with a given output name owns it.
pub fn output_owners(inputs: &[PathBuf], out_dir: &Path) -> Vec<Option<usize>> {
    let mut owner: std::collections::HashMap<PathBuf, usize> = Default::default();
    inputs
        .iter()
        .enumerate()
        .map(|(k, input)| {
            let first = *owner.entry(output_for(input, out_dir)).or_insert(k);
            (first != k).then_some(first)
        })
        .collect()
}

/// What a batch does with one input.
pub enum Job {
    /// Rig it.
    Rig,
    /// Keep the record of an earlier run (`--resume`).
    Keep(Box<Record>),
}

/// Rigs every input on a pool of `opts.threads` threads; `on_done` is called (from the
/// worker threads) as each input finishes. Records come back in input order. Inputs
/// whose output name another input already takes fail without being read.
pub fn run(
    inputs: &[PathBuf],
    opts: &BatchOptions,
    on_done: &(dyn Fn(&Record) + Sync),
) -> Result<Vec<Record>> {
    let jobs = inputs.iter().map(|_| Job::Rig).collect();
    run_jobs(inputs, jobs, opts, on_done)
}

/// [`run`] with a job per input: kept records come back as they are (`on_done` is
/// not called for them).
pub fn run_jobs(
    inputs: &[PathBuf],
    jobs: Vec<Job>,
    opts: &BatchOptions,
    on_done: &(dyn Fn(&Record) + Sync),
) -> Result<Vec<Record>> {
    if jobs.len() != inputs.len() {
        return Err(Error::Internal(format!(
            "{} jobs for {} inputs",
            jobs.len(),
            inputs.len()
        )));
    }
    fs::create_dir_all(opts.out_dir)
        .map_err(|e| Error::output(opts.out_dir, format!("cannot create the folder: {e}")))?;
    let threads = if opts.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        opts.threads
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("slicerig-batch-{i}"))
        .build()
        .map_err(|e| Error::Internal(format!("cannot start {threads} threads: {e}")))?;
    let owners = output_owners(inputs, opts.out_dir);
    let records = pool.install(|| {
        inputs
            .par_iter()
            .zip(jobs.into_par_iter())
            .zip(owners.par_iter())
            .map(|((input, job), clash)| {
                let output = output_for(input, opts.out_dir);
                let rec = match (job, clash) {
                    (Job::Keep(rec), _) => return *rec,
                    (_, Some(first)) => Record {
                        error: Some(Error::output(
                            &output,
                            format!(
                                "is already the output of {}; rename one of the two inputs",
                                inputs[*first].display()
                            ),
                        )),
                        ..Record::new(input)
                    },
                    (Job::Rig, None) => rig_one(input, &output, opts),
                };
                on_done(&rec);
                rec
            })
            .collect()
    });
    Ok(records)
}

/// The report: one JSON object per line, in input order.
pub fn report_jsonl(records: &[Record]) -> String {
    let mut s = String::new();
    for r in records {
        s.push_str(&r.to_json().to_string());
        s.push('\n');
    }
    s
}

/// The process exit code of a batch: 1 if any input failed for an internal or output
/// reason, else 2 if any input was bad, else 0.
pub fn exit_code(records: &[Record]) -> i32 {
    let classes: Vec<i32> = records.iter().map(Record::exit_class).collect();
    if classes.contains(&1) {
        1
    } else if classes.contains(&2) {
        2
    } else {
        0
    }
}

/// The summary table: input, status, seconds, error (or why a file was skipped); then
/// a line of totals.
pub fn summary_table(records: &[Record]) -> String {
    let rows: Vec<[String; 4]> = records
        .iter()
        .map(|r| {
            [
                r.input.display().to_string(),
                r.status().to_string(),
                format!("{:.2}", r.seconds),
                match (&r.kept, r.failed_checks.is_empty()) {
                    (Some(_), true) => "kept from the last report".to_string(),
                    (Some(_), false) => format!("kept: {}", r.failed_checks.join(", ")),
                    (None, _) => r
                        .short_error()
                        .or_else(|| r.skipped.clone())
                        .unwrap_or_else(|| r.failed_checks.join(", ")),
                },
            ]
        })
        .collect();
    let head = ["input", "status", "seconds", "error"].map(String::from);
    let width = |k: usize| {
        rows.iter()
            .chain(std::iter::once(&head))
            .map(|r| r[k].chars().count())
            .max()
            .unwrap_or(0)
    };
    let (w0, w1, w2) = (width(0), width(1), width(2));
    let mut s = String::new();
    for r in std::iter::once(&head).chain(&rows) {
        let line = format!("{:<w0$}  {:<w1$}  {:>w2$}  {}", r[0], r[1], r[2], r[3]);
        s.push_str(line.trim_end());
        s.push('\n');
    }
    let ok = records.iter().filter(|r| r.ok()).count();
    let doubtful = records.iter().filter(|r| r.status() == "doubtful").count();
    let bad = records.iter().filter(|r| r.exit_class() == 2).count();
    let skipped = records.iter().filter(|r| r.skipped.is_some()).count();
    let other = records.len() - ok - bad - skipped;
    s.push_str(&format!(
        "{ok} rigged{}, {bad} bad input{}, {other} other error{}{}\n",
        if doubtful > 0 {
            format!(" ({doubtful} doubtful)")
        } else {
            String::new()
        },
        if bad == 1 { "" } else { "s" },
        if other == 1 { "" } else { "s" },
        if skipped > 0 {
            format!(", {skipped} skipped")
        } else {
            String::new()
        }
    ));
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs() {
        assert!(glob_match("*_scan.ply", "a_scan.ply"));
        assert!(glob_match("*_scan.ply", "_scan.ply"));
        assert!(!glob_match("*_scan.ply", "a_scan.obj"));
        assert!(glob_match("a?c*", "abc"));
        assert!(glob_match("a?c*", "abcdef"));
        assert!(!glob_match("a?c", "ac"));
        assert!(glob_match("*", ""));
        assert!(glob_match("**a*b", "xxaYYb"));
        assert!(!glob_match("*a*b", "xxaYYbc"));
        assert!(glob_match("*.*", "scan.tar.gz"));
        assert!(glob_match("é?.ply", "éa.ply"));
        assert!(!glob_match("A*", "a"));
    }

    #[test]
    fn outputs_and_extensions() {
        assert_eq!(
            output_for(Path::new("in/x.y.PLY"), Path::new("out")),
            Path::new("out/x.y.glb")
        );
        assert!(is_scan(Path::new("a.PlY")));
        assert!(is_scan(Path::new("a.txt")));
        assert!(!is_scan(Path::new("a.jsonl")));
        assert!(!is_scan(Path::new("ply")));
    }
}

//! `batch` (many scans, one report; a shard of them; a resumed run) and `report merge`
//! (the shards' reports as one): flags in, the library's batch out, the table and the
//! closing lines on stdout.

use super::args::{Common, RigArgs};
use super::pictures;
use super::ui::{self, count, file_name, Ui};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use slicerig::batch::resume::{self, Journal, Plan};
use slicerig::batch::{self, merge, BatchOptions, Job, Record, Shard};
use slicerig::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// What `batch` rigs, where, and how.
#[derive(Args)]
pub struct BatchArgs {
    /// Folders (their .ply .obj .glb .gltf .xyz .pts .csv .txt files; other files are
    /// listed as skipped), globs with * and ? in the file name (quote them:
    /// 'scans/*_scan.ply'), or files.
    #[arg(required = true)]
    inputs: Vec<PathBuf>,
    /// Output folder (created if missing).
    #[arg(short, long)]
    output: PathBuf,
    /// Scans rigged at once (default: one per available core).
    #[arg(short, long, default_value_t = 0, hide_default_value = true)]
    jobs: usize,
    /// The report file (default: OUTDIR/report.jsonl, or OUTDIR/report-K-of-N.jsonl
    /// with --shard).
    #[arg(long)]
    report: Option<PathBuf>,
    /// Rig only shard K of N (1 ≤ K ≤ N): the inputs whose file name (without its
    /// extension) hashes to K, so N jobs with the same arguments rig every input once.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Keep the inputs the report already has as ok or doubtful whose glb is there and
    /// not older than the scan, and rig the rest: an interrupted run continues (an
    /// existing output is still replaced only with --force).
    #[arg(long)]
    resume: bool,
}

/// `report`'s actions.
#[derive(Subcommand)]
pub enum ReportCmd {
    /// Merge batch reports (the shards' report-K-of-N.jsonl) into one, each input once;
    /// an input twice with different results is refused.
    Merge {
        /// The reports.
        #[arg(required = true)]
        reports: Vec<PathBuf>,
        /// The merged report.
        #[arg(short, long)]
        output: PathBuf,
        /// Replace an existing output file.
        #[arg(long)]
        force: bool,
    },
}

/// The batch's progress bar (hidden when not [`Ui::live`]).
fn batch_progress(ui: &Ui, files: usize) -> ProgressBar {
    let pb = if ui.live() {
        ProgressBar::with_draw_target(Some(files as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} ETA {eta} {msg}",
    ) {
        pb.set_style(style);
    }
    pb.enable_steady_tick(Duration::from_millis(200));
    pb
}

/// The inputs of this run (this shard's, with `--shard`) and the line saying which
/// share they are.
fn inputs_of(args: &BatchArgs, shard: Option<Shard>) -> Result<(batch::Inputs, Option<String>)> {
    let found = batch::collect_inputs(&args.inputs)?;
    for note in &found.notes {
        eprintln!("slicerig: {note}");
    }
    if found.files.is_empty() {
        let skipped = match found.skipped.len() {
            0 => String::new(),
            n => format!(" ({} of other types skipped)", count(n, "file", "files")),
        };
        return Err(Error::bad_input(
            args.inputs.first().map_or(Path::new("."), |p| p.as_path()),
            format!("no scan files to rig{skipped}"),
        ));
    }
    let Some(shard) = shard else {
        return Ok((found, None));
    };
    let (found, all) = shard.select(found);
    let mut line = format!(
        "shard {shard}: {} of {} scans",
        found.files.len(),
        all.files
    );
    if all.skipped > 0 {
        line.push_str(&format!(
            ", {} of {} other files",
            found.skipped.len(),
            all.skipped
        ));
    }
    Ok((found, Some(line)))
}

/// What `--resume` kept and redid, in one line.
fn resume_line(plan: &Plan, report: &Path) -> String {
    let mut line = format!(
        "resume: {} kept from {}, {} rigged again",
        plan.kept,
        report.display(),
        plan.jobs.len() - plan.kept
    );
    if plan.stale > 0 {
        let n = count(plan.stale, "output", "outputs");
        line.push_str(&format!(
            " ({n} older than the scan: replaced only with --force)"
        ));
    }
    if plan.dropped > 0 {
        let n = count(plan.dropped, "line", "lines");
        line.push_str(&format!("; dropped {n} of inputs not named this time"));
    }
    if plan.unreadable > 0 {
        let n = count(plan.unreadable, "unreadable line", "unreadable lines");
        line.push_str(&format!("; {n} of the report ignored"));
    }
    line
}

/// Runs a batch; returns its exit code.
pub fn batch_cmd(ui: &Ui, args: &BatchArgs, rig: &RigArgs, common: &Common) -> Result<i32> {
    let start = Instant::now();
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    pictures::check_debug_dir(common.debug_dir.as_deref())?;
    let opts = rig.options(common.params.params()?, Path::new("--up/--front"))?;
    let (found, shard_line) = inputs_of(args, shard)?;
    let out_dir = args.output.as_path();
    let report_path = args
        .report
        .clone()
        .unwrap_or_else(|| out_dir.join(shard.map_or("report.jsonl".into(), |s| s.report_name())));
    let plan = if args.resume {
        let plan = resume::plan(&found.files, out_dir, &report_path)?;
        // A report none of whose lines is for these inputs is kept unless asked:
        // resuming from another folder, or with other arguments, would empty it.
        if plan.matched == 0 && plan.dropped > 0 && !common.force {
            return Err(Error::output(
                &report_path,
                "has no line for these inputs (resume from the folder the batch ran in, with its arguments; --force starts the report over)",
            ));
        }
        plan
    } else if report_path.exists() && !common.force {
        // Refused before any work: the report is an output like the others.
        return Err(Error::output(
            &report_path,
            "already exists; pass --force to replace it (or --report FILE, or --resume)",
        ));
    } else {
        resume::fresh(found.files.len())
    };
    let kept: Vec<&Record> = plan
        .jobs
        .iter()
        .filter_map(|j| match j {
            Job::Keep(r) => Some(r.as_ref()),
            Job::Rig => None,
        })
        .collect();
    let journal = Journal::start(&report_path, shard, &kept, args.resume || common.force)?;
    let bopts = BatchOptions {
        rig: &opts,
        out_dir,
        force: common.force,
        debug_dir: common.debug_dir.as_deref(),
        threads: args.jobs,
    };
    let resumed = args.resume.then(|| resume_line(&plan, &report_path));
    let pb = batch_progress(ui, plan.jobs.len() - plan.kept);
    let verbose = ui.verbose;
    let on_done = |r: &Record| {
        journal.append(r);
        pb.inc(1);
        pb.set_message(file_name(&r.input));
        if let Some(e) = &r.error {
            pb.suspend(|| eprintln!("slicerig: {e}"));
        } else if verbose {
            pb.suspend(|| eprintln!("{}", ui::timings(&r.input, &r.timings, r.seconds)));
        }
    };
    let records = batch::run_jobs(&found.files, plan.jobs, &bopts, &on_done);
    pb.finish_and_clear();
    let mut records = records?;
    records.extend(found.skipped.iter().map(|(f, why)| Record::skipped(f, why)));
    journal.finish(&records)?;
    if !ui.quiet {
        print!("{}", batch::summary_table(&records));
        for line in shard_line.iter().chain(&resumed) {
            println!("{line}");
        }
        println!(
            "{:.1} s; report: {}",
            start.elapsed().as_secs_f64(),
            report_path.display()
        );
    }
    Ok(batch::exit_code(&records))
}

/// Runs `report merge`.
pub fn report_cmd(ui: &Ui, cmd: &ReportCmd) -> Result<i32> {
    let ReportCmd::Merge {
        reports,
        output,
        force,
    } = cmd;
    let mut texts = Vec::new();
    for r in reports {
        batch::check_not_input(r, output)?;
        let text = std::fs::read_to_string(r)
            .map_err(|e| Error::bad_input(r, format!("cannot read: {e}")))?;
        texts.push((r.clone(), text));
    }
    let merged = merge::merge(&texts)?;
    batch::write_atomic(output, merged.text().as_bytes(), *force)?;
    if !ui.quiet {
        for note in &merged.notes {
            eprintln!("slicerig: warning: {note}");
        }
        let [ok, doubtful, error, skipped] = merged.counts();
        let twice = match merged.duplicates {
            0 => String::new(),
            n => format!(
                "; {} named twice with the same result",
                count(n, "input", "inputs")
            ),
        };
        println!(
            "{} from {}: {ok} ok, {doubtful} doubtful, {}, {skipped} skipped{twice}; wrote {}",
            count(merged.lines.len(), "input", "inputs"),
            count(reports.len(), "report", "reports"),
            count(error, "error", "errors"),
            output.display()
        );
    }
    Ok(0)
}

//! The report as the batch's memory: written line by line as inputs finish (so a run
//! that is killed leaves a report of what it did), rewritten whole in input order at
//! the end; and `--resume`, which reads it back and keeps what is still good.
//!
//! An input is kept when the report has its line with status `ok` or `doubtful`, the
//! line's output is this run's output for it, and that glb exists and is not older
//! than the input (as `make` decides). The others are rigged as without `--resume`:
//! an existing output (older than its scan, or with no line) is refused without
//! `--force`, so resuming never replaces a file unasked. Lines are matched to inputs by
//! path (the same file however it was spelt), so resume from the folder the run
//! started in.

use super::{output_for, output_owners, Job, Record, Shard};
use crate::error::{Error, Result};
use std::collections::HashMap;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What `--resume` decided, input by input.
pub struct Plan {
    /// One job per input, in input order.
    pub jobs: Vec<Job>,
    /// Inputs kept from the report.
    pub kept: usize,
    /// Inputs whose output the report names but that is older than the scan (rigged
    /// again only with `--force`).
    pub stale: usize,
    /// Lines of the report that are not JSON objects naming an input (a line cut short
    /// when the run was killed): their inputs are rigged again.
    pub unreadable: usize,
    /// Inputs of this run the report has a line for.
    pub matched: usize,
    /// Inputs of the report that are not inputs of this run: their lines are dropped.
    pub dropped: usize,
}

/// The same file, or the path as it is when it cannot be resolved.
fn file_key(p: &Path) -> PathBuf {
    p.canonicalize().unwrap_or_else(|_| p.to_path_buf())
}

/// The report's lines by input (the last line of an input wins), and how many lines
/// could not be read. A missing report is an empty one.
fn read_lines(report: &Path) -> Result<(HashMap<PathBuf, serde_json::Value>, usize)> {
    let text = match fs::read(report) {
        Ok(bytes) => String::from_utf8_lossy(&bytes).into_owned(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => String::new(),
        Err(e) => return Err(Error::output(report, format!("cannot read: {e}"))),
    };
    let mut lines = HashMap::new();
    let mut unreadable = 0;
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        let v = serde_json::from_str::<serde_json::Value>(line).ok();
        let key = v
            .as_ref()
            .and_then(|v| v.get("input")?.as_str())
            .map(|i| file_key(Path::new(i)));
        match (key, v) {
            (Some(key), Some(v)) => {
                lines.insert(key, v);
            }
            _ => unreadable += 1,
        }
    }
    Ok((lines, unreadable))
}

/// True when `b` was modified no earlier than `a`.
fn not_older(b: &Path, a: &Path) -> bool {
    let time = |p: &Path| fs::metadata(p).and_then(|m| m.modified()).ok();
    match (time(a), time(b)) {
        (Some(a), Some(b)) => b >= a,
        _ => false,
    }
}

/// Reads `report` and decides, for each input, whether its earlier result is kept or
/// it is rigged again (see the module's comment).
pub fn plan(inputs: &[PathBuf], out_dir: &Path, report: &Path) -> Result<Plan> {
    let (lines, unreadable) = read_lines(report)?;
    let owners = output_owners(inputs, out_dir);
    let (mut kept, mut stale, mut matched) = (0, 0, 0);
    let jobs = inputs
        .iter()
        .zip(&owners)
        .map(|(input, clash)| {
            let output = output_for(input, out_dir);
            let line = lines.get(&file_key(input));
            matched += usize::from(line.is_some());
            // The line that says this input wrote this output.
            let done = line.filter(|l| {
                clash.is_none()
                    && matches!(l["status"].as_str(), Some("ok" | "doubtful"))
                    && l["output"]
                        .as_str()
                        .is_some_and(|o| file_key(Path::new(o)) == file_key(&output))
            });
            match done {
                Some(line) if output.is_file() && not_older(&output, input) => {
                    kept += 1;
                    Job::Keep(Box::new(Record::resumed(input, line)))
                }
                Some(_) => {
                    stale += usize::from(output.exists());
                    Job::Rig
                }
                None => Job::Rig,
            }
        })
        .collect();
    Ok(Plan {
        jobs,
        kept,
        stale,
        unreadable,
        matched,
        dropped: lines.len() - matched,
    })
}

/// One line of the report: a kept line as it was, marked `"resumed": true`; a new one
/// with the shard that made it (when the batch is sharded).
pub fn report_line(r: &Record, shard: Option<Shard>) -> String {
    let mut v = r.to_json();
    if r.kept.is_none() {
        if let (Some(s), Some(obj)) = (shard, v.as_object_mut()) {
            obj.insert("shard".into(), s.to_string().into());
        }
    }
    let mut s = v.to_string();
    s.push('\n');
    s
}

/// The report being written: lines appended as inputs finish, then the whole report
/// in input order.
pub struct Journal {
    path: PathBuf,
    shard: Option<Shard>,
    file: Mutex<Option<fs::File>>,
}

impl Journal {
    /// Starts the report with the lines `kept` from an earlier run; `replace` allows
    /// writing over an existing report (`--force`, `--resume`).
    pub fn start(
        path: &Path,
        shard: Option<Shard>,
        kept: &[&Record],
        replace: bool,
    ) -> Result<Self> {
        let text: String = kept.iter().map(|r| report_line(r, shard)).collect();
        super::write_atomic(path, text.as_bytes(), replace)?;
        let file = fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| Error::output(path, format!("cannot append to: {e}")))?;
        Ok(Journal {
            path: path.to_path_buf(),
            shard,
            file: Mutex::new(Some(file)),
        })
    }

    /// Adds the line of a finished input, in one write. A line lost here (a full disk)
    /// only means a resumed run rigs that input again; the final report is written whole.
    pub fn append(&self, r: &Record) {
        let line = report_line(r, self.shard);
        if let Ok(mut guard) = self.file.lock() {
            if let Some(f) = guard.as_mut() {
                let _ = f.write_all(line.as_bytes());
            }
        }
    }

    /// Replaces the lines appended so far with the whole report, in input order.
    pub fn finish(self, records: &[Record]) -> Result<()> {
        if let Ok(mut guard) = self.file.lock() {
            guard.take();
        }
        let text: String = records.iter().map(|r| report_line(r, self.shard)).collect();
        super::write_atomic(&self.path, text.as_bytes(), true)
    }
}

/// The plan of a run without `--resume`: every input rigged.
pub fn fresh(inputs: usize) -> Plan {
    Plan {
        jobs: (0..inputs).map(|_| Job::Rig).collect(),
        kept: 0,
        stale: 0,
        unreadable: 0,
        matched: 0,
        dropped: 0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn line(input: &Path, status: &str, output: Option<&Path>) -> String {
        let v = serde_json::json!({
            "input": input.display().to_string(),
            "status": status,
            "output": output.map(|o| o.display().to_string()),
            "failed_checks": if status == "doubtful" { vec!["arms"] } else { vec![] },
        });
        format!("{v}\n")
    }

    #[test]
    fn keeps_only_what_is_done_and_up_to_date() {
        let dir = std::env::temp_dir().join(format!("slicerig-resume-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        let (inp, out) = (dir.join("in"), dir.join("out"));
        fs::create_dir_all(&inp).expect("in/");
        fs::create_dir_all(&out).expect("out/");
        let names = ["done", "doubt", "gone", "old", "failed", "unlisted", "cut"];
        let mut inputs: Vec<PathBuf> = names.iter().map(|n| inp.join(format!("{n}.ply"))).collect();
        // Same output name as done.ply: never kept, its line notwithstanding.
        inputs.push(inp.join("done.obj"));
        for i in &inputs {
            fs::write(i, b"scan").expect("input");
        }
        let glb = |n: &str| out.join(format!("{n}.glb"));
        for n in ["done", "doubt", "old", "failed", "unlisted", "cut"] {
            fs::write(glb(n), b"glTF").expect("glb");
        }
        let an_hour_ago = fs::metadata(&inputs[3])
            .and_then(|m| m.modified())
            .expect("mtime")
            - Duration::from_secs(3600);
        fs::File::options()
            .write(true)
            .open(glb("old"))
            .and_then(|f| f.set_modified(an_hour_ago))
            .expect("set mtime");
        let mut report = String::new();
        for (i, status) in [(0, "ok"), (1, "doubtful"), (2, "ok"), (3, "ok"), (7, "ok")] {
            let n = inputs[i]
                .file_stem()
                .map(|s| s.to_string_lossy().to_string());
            report += &line(&inputs[i], status, Some(&glb(&n.unwrap_or_default())));
        }
        report += &line(&inputs[4], "error", None);
        let cut = line(&inputs[6], "ok", Some(&glb("cut")));
        report += &cut[..cut.len() / 2];
        let path = dir.join("report.jsonl");
        fs::write(&path, report).expect("report");

        let p = plan(&inputs, &out, &path).expect("plan");
        let kept: Vec<bool> = p.jobs.iter().map(|j| matches!(j, Job::Keep(_))).collect();
        assert_eq!(kept, [true, true, false, false, false, false, false, false]);
        assert_eq!((p.kept, p.stale, p.unreadable, p.dropped), (2, 1, 1, 0));
        // Without done.ply, done.obj owns done.glb, and its line is kept.
        let fewer = plan(&inputs[1..], &out, &path).expect("plan");
        assert_eq!((fewer.kept, fewer.dropped), (2, 1));
        if let Job::Keep(r) = &p.jobs[1] {
            assert_eq!(r.status(), "doubtful");
            assert_eq!(r.to_json()["resumed"], true);
            assert_eq!(r.failed_checks, ["arms"]);
        }
        let none = plan(&inputs, &out, &dir.join("missing.jsonl")).expect("plan");
        assert_eq!((none.kept, none.unreadable), (0, 0));
        let _ = fs::remove_dir_all(&dir);
    }
}

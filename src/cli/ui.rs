//! What goes to stderr besides errors: the progress spinner, warnings, stage timings
//! and the one summary line of a successful `rig` or `skeleton`. `-q` silences all of
//! it; errors are printed by `main`.

use glam::Vec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::cell::Cell;
use std::io::IsTerminal;
use std::path::Path;
use std::time::Duration;

#[derive(Clone)]
pub struct Ui {
    pub quiet: bool,
    pub verbose: bool,
    /// Warnings printed so far (the summary line counts them).
    warnings: Cell<usize>,
}

impl Ui {
    pub fn new(quiet: bool, verbose: bool) -> Self {
        Ui {
            quiet,
            verbose: verbose && !quiet,
            warnings: Cell::new(0),
        }
    }

    /// Progress is drawn only for a person: stderr a terminal, and no -q.
    pub fn live(&self) -> bool {
        !self.quiet && std::io::stderr().is_terminal()
    }

    /// A spinner with stage messages (hidden when not [`Ui::live`]).
    pub fn spinner(&self) -> ProgressBar {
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

    /// One warning line about `input` on stderr (none with -q).
    pub fn warn(&self, input: &Path, msg: &str) {
        self.warnings.set(self.warnings.get() + 1);
        if !self.quiet {
            eprintln!("slicerig: warning: {}: {msg}", input.display());
        }
    }

    pub fn warnings(&self) -> usize {
        self.warnings.get()
    }

    /// The closing line of a successful run, e.g. `slicerig: wrote out.glb — 22 joints,
    /// 12,345 vertices, 0 warnings, 1.4 s`.
    pub fn summary(&self, line: &str) {
        if !self.quiet {
            eprintln!("slicerig: {line}");
        }
    }
}

/// The `-v` table: seconds per stage, then the total. The seconds come first, so that a
/// long stage name (a skeleton reading with its retries named) does not push every
/// figure to the far right.
pub fn timings(what: &Path, timings: &[(String, f64)], total: f64) -> String {
    let mut s = format!("slicerig: {}: stage timings\n", what.display());
    for (name, t) in timings {
        s.push_str(&format!("  {t:8.3} s  {name}\n"));
    }
    s.push_str(&format!("  {total:8.3} s  total"));
    s
}

pub fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| p.display().to_string())
}

/// `12345` as `12,345`.
pub fn thousands(n: usize) -> String {
    let digits = n.to_string();
    let mut s = String::new();
    for (i, c) in digits.chars().enumerate() {
        if i > 0 && (digits.len() - i).is_multiple_of(3) {
            s.push(',');
        }
        s.push(c);
    }
    s
}

/// `1 warning`, `2 warnings`, `12,345 vertices`.
pub fn count(n: usize, one: &str, many: &str) -> String {
    format!("{} {}", thousands(n), if n == 1 { one } else { many })
}

/// The nearest axis' name when `d` is within about 10° of it.
pub fn axis_name(d: Vec3) -> &'static str {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_read_as_words() {
        assert_eq!(thousands(0), "0");
        assert_eq!(thousands(999), "999");
        assert_eq!(thousands(1000), "1,000");
        assert_eq!(thousands(115138), "115,138");
        assert_eq!(thousands(1234567), "1,234,567");
        assert_eq!(count(1, "warning", "warnings"), "1 warning");
        assert_eq!(count(0, "warning", "warnings"), "0 warnings");
        assert_eq!(count(12345, "vertex", "vertices"), "12,345 vertices");
    }

    #[test]
    fn the_timing_table_keeps_its_figures_in_one_column() {
        let long =
            "rig and self-check: a 2x finer grid, contacts cut — failed spine_runs_to_the_head";
        let rows = [("read".to_string(), 0.012), (long.to_string(), 0.5)];
        let t = timings(Path::new("a.ply"), &rows, 1.25);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 4, "{t}");
        assert_eq!(lines[1], "     0.012 s  read");
        assert!(
            lines[2].starts_with("     0.500 s  rig and self-check"),
            "{t}"
        );
        assert_eq!(lines[3], "     1.250 s  total");
    }
}

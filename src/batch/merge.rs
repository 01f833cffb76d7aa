//! `slicerig report merge`: the reports of a sharded batch (`report-K-of-N.jsonl`, one
//! per shard) as one report, each input once, sorted by input. An input named twice
//! with the same status and output is kept once; with another result it is refused,
//! naming both lines. Lines are taken as they are.

use super::Shard;
use crate::error::{Error, Result};
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// The merged report.
pub struct Merged {
    /// One line per input, sorted by input.
    pub lines: Vec<serde_json::Value>,
    /// Lines that repeated another with the same result.
    pub duplicates: usize,
    /// What the caller may want to tell: shards with no line (an empty shard or a
    /// report not given), lines of different splits.
    pub notes: Vec<String>,
}

impl Merged {
    /// The report's text, one JSON object per line.
    pub fn text(&self) -> String {
        self.lines.iter().map(|l| format!("{l}\n")).collect()
    }

    /// How many inputs had each status: `[ok, doubtful, error, skipped]`.
    pub fn counts(&self) -> [usize; 4] {
        let n = |s: &str| self.lines.iter().filter(|l| l["status"] == s).count();
        [n("ok"), n("doubtful"), n("error"), n("skipped")]
    }
}

/// Where a line was read: report and line number.
fn at(path: &Path, line: usize) -> String {
    format!("{}:{line}", path.display())
}

/// The result a line records: its status and its output.
fn result(l: &serde_json::Value) -> (String, String) {
    let s = |k: &str| l[k].as_str().unwrap_or("none").to_string();
    (s("status"), s("output"))
}

/// Merges the `(path, text)` of each report; see the module's comment.
pub fn merge(reports: &[(PathBuf, String)]) -> Result<Merged> {
    let mut lines: Vec<serde_json::Value> = Vec::new();
    let mut first: HashMap<String, (usize, String)> = HashMap::new();
    let mut duplicates = 0;
    for (path, text) in reports {
        for (i, raw) in text.lines().enumerate() {
            if raw.trim().is_empty() {
                continue;
            }
            let bad = |why: &str| Error::bad_input(path, format!("line {}: {why}", i + 1));
            let v: serde_json::Value = serde_json::from_str(raw)
                .map_err(|e| bad(&format!("not JSON ({e}); a shard cut short?")))?;
            let (Some(input), Some(_)) = (v["input"].as_str(), v["status"].as_str()) else {
                return Err(bad("not a batch report line (no input or status)"));
            };
            match first.get(input) {
                Some((k, _)) if result(&lines[*k]) == result(&v) => duplicates += 1,
                Some((k, there)) => {
                    let ((s0, o0), (s1, o1)) = (result(&lines[*k]), result(&v));
                    return Err(bad(&format!(
                        "{input} is also in {there} with another result ({s0}, output {o0}; here {s1}, output {o1})"
                    )));
                }
                None => {
                    first.insert(input.to_string(), (lines.len(), at(path, i + 1)));
                    lines.push(v);
                }
            }
        }
    }
    lines.sort_by(|a, b| a["input"].as_str().cmp(&b["input"].as_str()));
    let notes = shard_notes(&lines);
    Ok(Merged {
        lines,
        duplicates,
        notes,
    })
}

/// When every line says its shard: the shards of that split with no line, or that the
/// lines come from different splits.
fn shard_notes(lines: &[serde_json::Value]) -> Vec<String> {
    let shards: Option<Vec<Shard>> = lines
        .iter()
        .map(|l| l["shard"].as_str().and_then(|s| Shard::parse(s).ok()))
        .collect();
    let Some(shards) = shards.filter(|s| !s.is_empty()) else {
        return Vec::new();
    };
    let splits: BTreeSet<u32> = shards.iter().map(|s| s.n).collect();
    if splits.len() > 1 {
        let list: Vec<String> = splits.iter().map(|n| format!("{n} shards")).collect();
        return vec![format!(
            "the reports come from different splits ({}): inputs may be missing",
            list.join(", ")
        )];
    }
    let n = shards[0].n;
    let seen: BTreeSet<u32> = shards.iter().map(|s| s.k).collect();
    let missing: Vec<String> = (1..=n)
        .filter(|k| !seen.contains(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if missing.is_empty() {
        return Vec::new();
    }
    vec![format!(
        "no line from shard {} (a shard with no inputs, or its report was not given)",
        missing.join(", ")
    )]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(lines: &[&str]) -> String {
        lines.iter().map(|l| format!("{l}\n")).collect()
    }

    #[test]
    fn merges_and_refuses_conflicts() {
        let a = report(&[
            r#"{"input":"in/b.ply","status":"ok","output":"out/b.glb","shard":"1/3"}"#,
            r#"{"input":"in/c.md","status":"skipped","output":null,"shard":"1/3"}"#,
        ]);
        let b = report(&[
            r#"{"input":"in/a.ply","status":"error","output":null,"shard":"2/3"}"#,
            r#"{"input":"in/b.ply","status":"ok","output":"out/b.glb","shard":"1/3","resumed":true}"#,
        ]);
        let m = merge(&[("r1".into(), a.clone()), ("r2".into(), b)]).expect("merge");
        let inputs: Vec<&str> = m.lines.iter().filter_map(|l| l["input"].as_str()).collect();
        assert_eq!(inputs, ["in/a.ply", "in/b.ply", "in/c.md"]);
        assert_eq!(m.duplicates, 1);
        assert_eq!(m.counts(), [1, 0, 1, 1]);
        assert_eq!(m.notes.len(), 1);
        assert!(m.notes[0].contains("shard 3/3"), "{:?}", m.notes);
        assert_eq!(m.text().lines().count(), 3);

        let conflict = report(&[r#"{"input":"in/b.ply","status":"error","output":null}"#]);
        let e = merge(&[("r1".into(), a.clone()), ("r3".into(), conflict)])
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.starts_with("r3: line 1: in/b.ply is also in r1:1"), "{e}");
        assert!(!e.contains('\n'));

        let cut = format!("{a}{{\"input\":\"in/d.p");
        let e = merge(&[("r4".into(), cut)]).err().map(|e| e.to_string());
        assert!(e.is_some_and(|e| e.starts_with("r4: line 3: not JSON")));
    }
}

//! `--shard K/N`: one of N machines rigs its share of a scan library. Which share a
//! file is in depends only on its name and N — not on the machine, the order of the
//! arguments, or which other files exist — so N jobs given the same arguments rig
//! every input exactly once between them.
//!
//! The name is the file's stem (the name without its last extension), which is the
//! name of its output `OUTDIR/<stem>.glb`: two inputs that would write the same output
//! always fall in the same shard, where the clash is reported as without shards. The
//! stem's bytes go through 64-bit FNV-1a, a fixed hash (Rust's own is seeded per
//! process), then MurmurHash3's 64-bit finalizer, and the shard is that mod N, plus 1.
//! FNV-1a alone mixes its last bytes poorly (its lowest bit is the parity of the
//! bytes' lowest bits, its high bits barely see the last byte), so names that differ
//! only at the end, as `s1`…`s500` or `female_walk`/`male_walk` do, could split
//! unevenly; the finalizer spreads every bit over all of them.

use super::Inputs;
use crate::error::{Error, Result};
use std::fmt;
use std::path::{Path, PathBuf};

/// Shard `k` of `n` (1 ≤ k ≤ n).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub k: u32,
    pub n: u32,
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl Shard {
    /// `K/N` with 1 ≤ K ≤ N, both written in decimal digits.
    pub fn parse(s: &str) -> Result<Shard> {
        let refuse = |why: &str| Error::bad_input(format!("--shard {s}"), why);
        let number = |t: &str| -> Option<u32> {
            if t.is_empty() || !t.bytes().all(|b| b.is_ascii_digit()) {
                return None;
            }
            t.parse().ok()
        };
        let Some((k, n)) = s.split_once('/') else {
            return Err(refuse("expected K/N, e.g. 1/8"));
        };
        let (Some(k), Some(n)) = (number(k), number(n)) else {
            return Err(refuse("expected K/N with whole numbers, e.g. 1/8"));
        };
        if n == 0 {
            return Err(refuse("N must be at least 1"));
        }
        if k == 0 || k > n {
            return Err(refuse(&format!("K must be from 1 to {n}")));
        }
        Ok(Shard { k, n })
    }

    /// The default report's name: `report-K-of-N.jsonl`.
    pub fn report_name(&self) -> String {
        format!("report-{}-of-{}.jsonl", self.k, self.n)
    }

    /// True when `path` is in this shard.
    pub fn contains(&self, path: &Path) -> bool {
        shard_of(path, self.n) == self.k
    }

    /// The inputs of this shard (scans and skipped files alike, each by its own name:
    /// every line of an unsharded report is in exactly one shard's report), and how
    /// many scans and skipped files there were in all.
    pub fn select(&self, inputs: Inputs) -> (Inputs, Counts) {
        let counts = Counts {
            files: inputs.files.len(),
            skipped: inputs.skipped.len(),
        };
        let files: Vec<PathBuf> = inputs
            .files
            .into_iter()
            .filter(|f| self.contains(f))
            .collect();
        let skipped = inputs
            .skipped
            .into_iter()
            .filter(|(f, _)| self.contains(f))
            .collect();
        let selected = Inputs {
            files,
            skipped,
            notes: inputs.notes,
        };
        (selected, counts)
    }
}

/// How many inputs the arguments named before they were split.
pub struct Counts {
    pub files: usize,
    pub skipped: usize,
}

/// 64-bit FNV-1a.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ b as u64).wrapping_mul(PRIME))
}

/// MurmurHash3's `fmix64`: every input bit reaches every output bit.
fn finalize(mut h: u64) -> u64 {
    h ^= h >> 33;
    h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
    h ^= h >> 33;
    h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    h ^ (h >> 33)
}

/// The shard (1 to `n`) of a file, from its stem; see the module's comment.
pub fn shard_of(path: &Path, n: u32) -> u32 {
    let stem = path.file_stem().unwrap_or(path.as_os_str());
    let h = finalize(fnv1a(stem.as_encoded_bytes()));
    (h % u64::from(n.max(1))) as u32 + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        assert_eq!(Shard::parse("1/2").ok(), Some(Shard { k: 1, n: 2 }));
        assert_eq!(Shard::parse("8/8").ok(), Some(Shard { k: 8, n: 8 }));
        assert_eq!(Shard::parse("1/1").ok(), Some(Shard { k: 1, n: 1 }));
        for bad in [
            "0/2", "3/2", "a/b", "1/0", "1", "1/2/3", "+1/2", " 1/2", "-1/2", "/2",
        ] {
            let e = Shard::parse(bad).expect_err(bad).to_string();
            assert!(e.starts_with(&format!("--shard {bad}: ")), "{e}");
            assert!(!e.contains('\n'), "{e}");
        }
        assert_eq!(Shard { k: 3, n: 8 }.report_name(), "report-3-of-8.jsonl");
    }

    #[test]
    fn the_hash_is_fixed() {
        // The published FNV-1a 64 test values.
        assert_eq!(fnv1a(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a(b"foobar"), 0x85944171f73967e8);
        // Pinned: a change here would move files between the shards of running jobs.
        assert_eq!(shard_of(Path::new("female_apose_scan.ply"), 8), 6);
        assert_eq!(
            shard_of(Path::new("s1.ply"), 2),
            shard_of(Path::new("s1"), 2)
        );
        // Only the stem counts: the folder, and the extension, do not.
        let n = 5;
        let s = shard_of(Path::new("a/b/alice_scan.ply"), n);
        assert_eq!(shard_of(Path::new("/elsewhere/alice_scan.obj"), n), s);
        assert_eq!(shard_of(Path::new("alice_scan"), n), s);
    }

    #[test]
    fn every_name_in_exactly_one_shard_and_roughly_even() {
        // Names that differ only at their end, the hard case for FNV-1a alone.
        let names: Vec<String> = (0..2000).map(|i| format!("s{i}.ply")).collect();
        for n in [1u32, 2, 3, 8] {
            let mut sizes = vec![0usize; n as usize];
            for name in &names {
                let p = Path::new(name);
                let owners: Vec<u32> = (1..=n).filter(|&k| Shard { k, n }.contains(p)).collect();
                assert_eq!(owners.len(), 1, "{name} in {owners:?} of {n}");
                sizes[owners[0] as usize - 1] += 1;
            }
            let even = names.len() / n as usize;
            for s in &sizes {
                assert!(s.abs_diff(even) * 5 < even, "{n} shards: {sizes:?}");
            }
        }
    }
}

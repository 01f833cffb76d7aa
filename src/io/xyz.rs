//! Plain point lists (`.xyz`, `.pts`, `.csv`, `.txt`, `.asc`): rows of x y z numbers, with
//! comments, a header line or a point count allowed, and extra columns ignored.
//!
//! In: the file's text. Out: the points in file order, or a message.

use super::quote;
use crate::geometry::Geometry;
use glam::Vec3;

type Res<T> = std::result::Result<T, String>;

fn is_comment(line: &str) -> bool {
    line.starts_with('#') || line.starts_with("//")
}

/// Fields of a line. With semicolons as separators a comma may be a decimal comma, so it
/// only separates fields when there is no semicolon on the line.
fn fields(line: &str) -> impl Iterator<Item = &str> {
    let semicolons = line.contains(';');
    line.split(move |c: char| c == ';' || c.is_whitespace() || (!semicolons && c == ','))
        .filter(|s| !s.is_empty())
}

fn number(tok: &str) -> Option<f32> {
    tok.parse::<f32>()
        .ok()
        .or_else(|| tok.replace(',', ".").parse::<f32>().ok())
}

/// How many of the first three fields are numbers, and how many fields there are.
fn shape(line: &str) -> (usize, usize) {
    let mut numeric = 0;
    let mut count = 0;
    for (k, f) in fields(line).enumerate() {
        count += 1;
        if k < 3 && number(f).is_some() {
            numeric += 1;
        }
    }
    (numeric, count)
}

/// A single integer: the point count that leads a PTS file (or block).
fn is_count_line(line: &str) -> bool {
    let mut f = fields(line);
    matches!((f.next(), f.next()), (Some(t), None) if t.parse::<u64>().is_ok())
}

/// True when the text reads as rows of at least three numbers (a header or count line
/// first is allowed).
pub fn looks_like_points(text: &str) -> bool {
    let mut data_rows = 0;
    for (k, line) in text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !is_comment(l))
        .take(20)
        .enumerate()
    {
        let (numeric, _) = shape(line);
        if numeric == 3 {
            data_rows += 1;
        } else if !(k == 0 || is_count_line(line)) {
            return false;
        }
    }
    data_rows > 0
}

pub fn parse(text: &str) -> Res<Geometry> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut positions = Vec::with_capacity(text.len() / 24);
    let mut first = true;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.trim();
        if line.is_empty() || is_comment(line) || is_count_line(line) {
            first = false;
            continue;
        }
        let mut xyz = [0f32; 3];
        let mut found = 0;
        let mut bad = None;
        for (slot, tok) in xyz.iter_mut().zip(fields(line)) {
            match number(tok) {
                Some(v) => *slot = v,
                None => {
                    bad = Some(tok);
                    break;
                }
            }
            found += 1;
        }
        if first && found < 3 {
            // A header line such as "x,y,z".
            first = false;
            continue;
        }
        first = false;
        if let Some(tok) = bad {
            return Err(format!("line {}: malformed number {}", i + 1, quote(tok)));
        }
        if found < 3 {
            return Err(format!(
                "line {}: expected x y z, found {found} value{}",
                i + 1,
                if found == 1 { "" } else { "s" }
            ));
        }
        positions.push(Vec3::from_array(xyz));
    }
    if positions.is_empty() {
        return Err("no points: no line holds x y z numbers".to_string());
    }
    Ok(Geometry {
        positions,
        triangles: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use std::fmt::Write as _;

    use crate::io::tests::{assert_err, cloud, load_err, load_ok};

    #[test]
    fn xyz_separators_comments_headers_counts_extra_columns() {
        let pts = cloud(120);
        let mut ws = String::from("# scanner output\n// more comment\n\n");
        for p in &pts {
            let _ = writeln!(ws, "{}\t{}  {} 0.5 0.5 0.5", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("a.xyz", &ws).positions, pts);
        let mut csv = String::from("x,y,z,intensity\n");
        for p in &pts {
            let _ = writeln!(csv, "{},{}, {},7", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("a.CSV", &csv).positions, pts);
        let mut semi = String::from("X;Y;Z\r\n");
        for p in &pts {
            let f = |v: f32| v.to_string().replace('.', ",");
            let _ = write!(semi, "{};{};{};1\r\n", f(p.x), f(p.y), f(p.z));
        }
        assert_eq!(load_ok("a.txt", &semi).positions, pts);
        let mut pts_file = format!("{}\n", pts.len());
        for p in &pts {
            let _ = writeln!(pts_file, "{} {} {} -1024 10 20 30", p.x, p.y, p.z);
        }
        assert_eq!(load_ok("a.pts", &pts_file).positions, pts);
    }

    #[test]
    fn xyz_errors() {
        let mut s = String::new();
        for p in cloud(150) {
            let _ = writeln!(s, "{} {} {}", p.x, p.y, p.z);
        }
        let m = load_err("bad.xyz", format!("{s}1.0 2.0 abc\n"));
        assert_err(&m, "line 151: malformed number 'abc'");
        let m = load_err("few.xyz", format!("{s}1.0 2.0\n"));
        assert_err(&m, "line 151: expected x y z, found 2 values");
        let m = load_err("none.csv", "x,y,z\n");
        assert_err(&m, "no points");
    }
}

//! The built-in 5×7 bitmap font [`Canvas::text`](super::Canvas::text) writes
//! with, and its metrics.

/// Horizontal advance of one character, in font dots.
pub(super) const CHAR_ADVANCE: i64 = 6;
/// Vertical advance of one line, in font dots (7 rows, 2 for descenders, 1
/// gap).
pub(super) const LINE_ADVANCE: i64 = 10;

/// Width and height in pixels of `s` written by [`Canvas::text`] at `scale`:
/// 6 dots per character less the last gap, and 9 dots for one line (7 for the
/// glyph, 2 below for descenders) plus 10 for each further line.
pub fn text_size(s: &str, scale: u32) -> (u32, u32) {
    if s.is_empty() {
        return (0, 0);
    }
    let k = scale.clamp(1, 16);
    let lines = s.split('\n');
    let (mut count, mut widest) = (0_u32, 0_u32);
    for line in lines {
        count = count.saturating_add(1);
        widest = widest.max(u32::try_from(line.chars().count()).unwrap_or(u32::MAX));
    }
    let w = widest.saturating_mul(6).saturating_sub(1).saturating_mul(k);
    let h = (count - 1)
        .saturating_mul(10)
        .saturating_add(9)
        .saturating_mul(k);
    (w, h)
}

/// How many dots a glyph is drawn below its cell's top, for letters that
/// hang under the baseline.
pub(super) fn descent(c: char) -> u32 {
    match c {
        'g' | 'p' | 'q' | 'y' => 2,
        ',' => 1,
        _ => 0,
    }
}

/// Bitmap of `?`, drawn for characters the font lacks.
pub(super) const QUESTION: &str = ".###. #...# ....# ..##. ..#.. ..... ..#..";

/// The 5×7 bitmap of `c` as seven rows of five dots, top row first, `#` for
/// ink and `.` for paper, rows separated by spaces.
fn glyph_art(c: char) -> Option<&'static str> {
    let art = match c {
        ' ' => "..... ..... ..... ..... ..... ..... .....",
        '0' => ".###. #...# #..## #.#.# ##..# #...# .###.",
        '1' => "..#.. .##.. ..#.. ..#.. ..#.. ..#.. .###.",
        '2' => ".###. #...# ....# ...#. ..#.. .#... #####",
        '3' => "##### ...#. ..#.. ...#. ....# #...# .###.",
        '4' => "...#. ..##. .#.#. #..#. ##### ...#. ...#.",
        '5' => "##### #.... ####. ....# ....# #...# .###.",
        '6' => "..##. .#... #.... ####. #...# #...# .###.",
        '7' => "##### ....# ...#. ..#.. .#... .#... .#...",
        '8' => ".###. #...# #...# .###. #...# #...# .###.",
        '9' => ".###. #...# #...# .#### ....# ...#. .##..",
        'A' => ".###. #...# #...# ##### #...# #...# #...#",
        'B' => "####. #...# #...# ####. #...# #...# ####.",
        'C' => ".###. #...# #.... #.... #.... #...# .###.",
        'D' => "###.. #..#. #...# #...# #...# #..#. ###..",
        'E' => "##### #.... #.... ####. #.... #.... #####",
        'F' => "##### #.... #.... ####. #.... #.... #....",
        'G' => ".###. #...# #.... #.### #...# #...# .####",
        'H' => "#...# #...# #...# ##### #...# #...# #...#",
        'I' => ".###. ..#.. ..#.. ..#.. ..#.. ..#.. .###.",
        'J' => "..### ...#. ...#. ...#. ...#. #..#. .##..",
        'K' => "#...# #..#. #.#.. ##... #.#.. #..#. #...#",
        'L' => "#.... #.... #.... #.... #.... #.... #####",
        'M' => "#...# ##.## #.#.# #.#.# #...# #...# #...#",
        'N' => "#...# #...# ##..# #.#.# #..## #...# #...#",
        'O' => ".###. #...# #...# #...# #...# #...# .###.",
        'P' => "####. #...# #...# ####. #.... #.... #....",
        'Q' => ".###. #...# #...# #...# #.#.# #..#. .##.#",
        'R' => "####. #...# #...# ####. #.#.. #..#. #...#",
        'S' => ".#### #.... #.... .###. ....# ....# ####.",
        'T' => "##### ..#.. ..#.. ..#.. ..#.. ..#.. ..#..",
        'U' => "#...# #...# #...# #...# #...# #...# .###.",
        'V' => "#...# #...# #...# #...# #...# .#.#. ..#..",
        'W' => "#...# #...# #...# #.#.# #.#.# #.#.# .#.#.",
        'X' => "#...# #...# .#.#. ..#.. .#.#. #...# #...#",
        'Y' => "#...# #...# .#.#. ..#.. ..#.. ..#.. ..#..",
        'Z' => "##### ....# ...#. ..#.. .#... #.... #####",
        'a' => "..... ..... .###. ....# .#### #...# .####",
        'b' => "#.... #.... #.##. ##..# #...# #...# ####.",
        'c' => "..... ..... .###. #.... #.... #...# .###.",
        'd' => "....# ....# .##.# #..## #...# #...# .####",
        'e' => "..... ..... .###. #...# ##### #.... .###.",
        'f' => "..##. .#..# .#... ###.. .#... .#... .#...",
        'g' => ".#### #...# #...# #...# .#### ....# .###.",
        'h' => "#.... #.... #.##. ##..# #...# #...# #...#",
        'i' => "..#.. ..... .##.. ..#.. ..#.. ..#.. .###.",
        'j' => "...#. ..... ..##. ...#. ...#. #..#. .##..",
        'k' => "#.... #.... #..#. #.#.. ##... #.#.. #..#.",
        'l' => ".##.. ..#.. ..#.. ..#.. ..#.. ..#.. .###.",
        'm' => "..... ..... ##.#. #.#.# #.#.# #.#.# #.#.#",
        'n' => "..... ..... #.##. ##..# #...# #...# #...#",
        'o' => "..... ..... .###. #...# #...# #...# .###.",
        'p' => "####. #...# #...# #...# ####. #.... #....",
        'q' => ".#### #...# #...# #...# .#### ....# ....#",
        'r' => "..... ..... #.##. ##..# #.... #.... #....",
        's' => "..... ..... .#### #.... .###. ....# ####.",
        't' => ".#... .#... ###.. .#... .#... .#..# ..##.",
        'u' => "..... ..... #...# #...# #...# #..## .##.#",
        'v' => "..... ..... #...# #...# #...# .#.#. ..#..",
        'w' => "..... ..... #...# #...# #.#.# #.#.# .#.#.",
        'x' => "..... ..... #...# .#.#. ..#.. .#.#. #...#",
        'y' => "#...# #...# #...# #...# .#### ....# .###.",
        'z' => "..... ..... ##### ...#. ..#.. .#... #####",
        '.' => "..... ..... ..... ..... ..... .##.. .##..",
        ',' => "..... ..... ..... ..... .##.. ..#.. .#...",
        '_' => "..... ..... ..... ..... ..... ..... #####",
        '-' => "..... ..... ..... ##### ..... ..... .....",
        ':' => "..... .##.. .##.. ..... .##.. .##.. .....",
        '(' => "...#. ..#.. .#... .#... .#... ..#.. ...#.",
        ')' => ".#... ..#.. ...#. ...#. ...#. ..#.. .#...",
        '/' => "..... ....# ...#. ..#.. .#... #.... .....",
        '+' => "..... ..#.. ..#.. ##### ..#.. ..#.. .....",
        '=' => "..... ..... ##### ..... ##### ..... .....",
        '<' => "...#. ..#.. .#... #.... .#... ..#.. ...#.",
        '>' => ".#... ..#.. ...#. ....# ...#. ..#.. .#...",
        '?' => QUESTION,
        _ => return None,
    };
    Some(art)
}

/// Rows of the glyph for `c`, top first, leftmost dot in bit 4.
pub(super) fn glyph(c: char) -> Option<[u8; 7]> {
    glyph_art(c).map(rows_of)
}

/// Turns glyph art into row bit masks; anything but `#` is paper.
pub(super) fn rows_of(art: &str) -> [u8; 7] {
    let mut rows = [0_u8; 7];
    for (row, text) in rows.iter_mut().zip(art.split(' ')) {
        for (col, dot) in text.bytes().take(5).enumerate() {
            if dot == b'#' {
                *row |= 0b10000 >> col;
            }
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::debug::raster::{Canvas, WHITE};

    #[test]
    fn font_covers_the_promised_characters() {
        let set = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz ._-:";
        let mut seen = std::collections::HashSet::new();
        for ch in set.chars().chain("?()/+=<>,".chars()) {
            let art = glyph_art(ch).unwrap_or_else(|| panic!("no glyph for {ch:?}"));
            let groups: Vec<&str> = art.split(' ').collect();
            assert_eq!(groups.len(), 7, "{ch:?}");
            assert!(
                groups
                    .iter()
                    .all(|g| g.len() == 5 && g.bytes().all(|b| b == b'#' || b == b'.')),
                "{ch:?} art {art:?}"
            );
            let rows = glyph(ch).unwrap_or_else(|| panic!("no glyph for {ch:?}"));
            assert!(rows.iter().all(|r| r >> 5 == 0), "{ch:?} wider than 5");
            assert_eq!(rows == [0; 7], ch == ' ', "{ch:?}");
            // No two characters share a bitmap.
            assert!(seen.insert(rows), "{ch:?} duplicates another glyph");
        }
        assert_eq!(glyph('\u{e9}'), None);
        assert_eq!(text_size("", 1), (0, 0));
        assert_eq!(text_size("ab", 1), (11, 9));
        assert_eq!(text_size("ab\nxyz", 2), (34, 38));

        let mut c = Canvas::new(30, 12, WHITE);
        c.text(1.0, 1.0, "Ag", [0, 0, 0], 1);
        // 'A' apex row, 'g' descender drawn below the baseline (row 7..8).
        assert_eq!(c.pixel(2, 1), Some([0, 0, 0]));
        assert_eq!(c.pixel(1, 1), Some(WHITE));
        assert_eq!(c.pixel(8, 9), Some([0, 0, 0]));
    }
}

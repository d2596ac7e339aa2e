//! `channel.profile_file`: a wall `H(x)` as a CSV table of two columns, `x` and `H`, in
//! metres (docs/CASE_FORMAT.md "A measured wall").
//!
//! One row per line, the two numbers separated by a comma (spaces around it are allowed);
//! empty lines and lines starting with `#` are skipped; the first remaining line may be a
//! header (two names, `x` first). The size is bounded before anything is read, so that no
//! file can exhaust memory. The rows themselves (finite, `x` strictly increasing, `H > 0`,
//! covering the channel) are checked by [`crate::channel::WallTable`].

use std::path::Path;

/// Files larger than this are refused before they are read.
pub const MAX_BYTES: u64 = 16 << 20;
/// At most this many rows.
pub const MAX_ROWS: usize = 200_000;

/// The rows of a wall file, with the 1-based line of each.
#[derive(Debug, Default, PartialEq)]
pub struct WallRows {
    pub x: Vec<f64>,
    pub h: Vec<f64>,
    pub lines: Vec<usize>,
}

/// Read the rows; an error says what is wrong, with the line when one line is to blame
/// (`"line 7: …"`).
pub fn read(path: &Path) -> Result<WallRows, String> {
    let size = std::fs::metadata(path)
        .map_err(|e| format!("cannot read it: {e}"))?
        .len();
    if size > MAX_BYTES {
        return Err(format!(
            "{size} bytes: a wall file of at most {} MiB ({MAX_ROWS} rows) is expected",
            MAX_BYTES >> 20
        ));
    }
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read it: {e}"))?;
    parse(&text)
}

/// [`read`] on the text of a file.
pub fn parse(text: &str) -> Result<WallRows, String> {
    let mut rows = WallRows::default();
    let mut first = true;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let content = raw.trim();
        if content.is_empty() || content.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = content.split(',').map(str::trim).collect();
        if fields.len() != 2 {
            return Err(format!(
                "line {line}: `{}`: expected two columns `x, H` separated by a comma",
                clip(content)
            ));
        }
        let numbers = (fields[0].parse::<f64>(), fields[1].parse::<f64>());
        match numbers {
            (Ok(x), Ok(h)) => {
                if rows.x.len() == MAX_ROWS {
                    return Err(format!("line {line}: more than {MAX_ROWS} rows"));
                }
                rows.x.push(x);
                rows.h.push(h);
                rows.lines.push(line);
            }
            (Err(_), Err(_)) if first => {
                let name = fields[0].to_ascii_lowercase();
                if !name.starts_with('x') {
                    return Err(format!(
                        "line {line}: header `{}`: expected the columns x, H in this order",
                        clip(content)
                    ));
                }
            }
            _ => {
                return Err(format!(
                    "line {line}: `{}`: expected two numbers x, H (m)",
                    clip(content)
                ))
            }
        }
        first = false;
    }
    Ok(rows)
}

/// A line as quoted in a message: at most 60 characters.
fn clip(s: &str) -> String {
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_rows_after_comments_and_a_header() {
        let rows = parse("# a pore\n\nx_m, H_m\n0, 5e-4\n1e-3 ,4e-4\n# end\n").unwrap();
        assert_eq!(rows.x, vec![0.0, 1e-3]);
        assert_eq!(rows.h, vec![5e-4, 4e-4]);
        assert_eq!(rows.lines, vec![4, 5]);
    }

    #[test]
    fn names_the_line_of_a_bad_row() {
        let e = parse("x,H\n0,1\n1;2\n").unwrap_err();
        assert!(e.starts_with("line 3:") && e.contains("comma"), "{e}");
        let e = parse("0,1\n1,abc\n").unwrap_err();
        assert!(e.starts_with("line 2:") && e.contains("two numbers"), "{e}");
        let e = parse("H,x\n0,1\n").unwrap_err();
        assert!(e.contains("x, H in this order"), "{e}");
        // A header only on the first line.
        let e = parse("0,1\nx,H\n").unwrap_err();
        assert!(e.starts_with("line 2:"), "{e}");
    }

    #[test]
    fn refuses_files_too_large_before_reading_them() {
        let dir = std::env::temp_dir().join(format!("capsule-wall-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("big.csv");
        let f = std::fs::File::create(&path).unwrap();
        f.set_len(MAX_BYTES + 1).unwrap();
        let e = read(&path).unwrap_err();
        assert!(e.contains("at most 16 MiB"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

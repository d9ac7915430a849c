//! CSV files of demonstrations and rollouts (`std` only).
//!
//! A demonstration file has a header row, a column `t` (seconds) and one column per DOF
//! with positions. Columns `<name>_d` and `<name>_dd` next to a position column `<name>`
//! are read as its velocity and acceleration (so a rollout file can be learned again).
//! Every error names the file, the row (1-based line number) and the column.
// No indexing that could panic on user data (unit tests may index).
#![cfg_attr(not(test), deny(clippy::indexing_slicing))]

use std::collections::HashMap;
use std::fs;
use std::path::Path;

use crate::error::{Error, Result};
use crate::trajectory::{Cleaning, Trajectory, MIN_SAMPLES};

fn err(file: &str, msg: String) -> Error {
    // a file name may hold a newline: messages stay one line
    let file: String = file
        .chars()
        .flat_map(|c| {
            let esc = c.is_control().then(|| c.escape_default());
            esc.into_iter()
                .flatten()
                .chain((!c.is_control()).then_some(c))
        })
        .collect();
    Error::Data(format!("{file}: {msg}"))
}

/// Reads a demonstration CSV file.
pub fn read_csv(path: &Path) -> Result<Trajectory> {
    let name = path.display().to_string();
    let bytes = fs::read(path).map_err(|e| err(&name, format!("cannot read: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        err(
            &name,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })?;
    parse_csv(&name, &text)
}

/// Parses CSV text; `file` is used in error messages.
pub fn parse_csv(file: &str, text: &str) -> Result<Trajectory> {
    let (tr, _) = parse(file, text, true)?;
    tr.validate().map_err(|e| err(file, e.to_string()))?;
    Ok(tr)
}

/// Reads a recorded demonstration and cleans it with [`Trajectory::cleaned`]: exact
/// duplicate rows are dropped (and listed by sample), repeated time stamps with different
/// values, time going back, near-duplicate time stamps and long gaps are rejected with
/// the row. Returns the cleaned trajectory and what was done.
pub fn read_csv_cleaned(path: &Path) -> Result<(Trajectory, Cleaning)> {
    let name = path.display().to_string();
    let bytes = fs::read(path).map_err(|e| err(&name, format!("cannot read: {e}")))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        err(
            &name,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        )
    })?;
    parse_csv_cleaned(&name, &text)
}

/// [`parse_csv`] for recorded data: time stamps need not increase; the result is
/// [`Trajectory::cleaned`] (errors name the CSV row).
pub fn parse_csv_cleaned(file: &str, text: &str) -> Result<(Trajectory, Cleaning)> {
    let (tr, rows) = parse(file, text, false)?;
    tr.clean_with(|k| match rows.get(k) {
        Some(r) => format!("row {r}"),
        None => format!("sample {}", k + 1),
    })
    .map_err(|e| err(file, e.to_string()))
}

/// Parses the text; `ordered` rejects time stamps that do not increase. Returns the
/// (unvalidated) trajectory and the 1-based line number of every sample.
fn parse(file: &str, text: &str, ordered: bool) -> Result<(Trajectory, Vec<usize>)> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut lines = text
        .split('\n')
        .map(|l| l.strip_suffix('\r').unwrap_or(l))
        .enumerate()
        .map(|(i, l)| (i + 1, l));
    let (_, header) = lines.find(|(_, l)| !l.trim().is_empty()).ok_or_else(|| {
        err(
            file,
            "empty file (expected a header row with a column 't')".into(),
        )
    })?;
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    if cols.len() == 1 {
        for delim in [';', '\t', ' '] {
            if header.contains(delim) {
                return Err(err(
                    file,
                    format!("row 1: header is not comma-separated (found {delim:?}); use commas"),
                ));
            }
        }
    }
    // column name → index (a map: a header of 10⁶ columns must not take 10¹² comparisons)
    let mut index: HashMap<&str, usize> = HashMap::with_capacity(cols.len());
    for (c, name) in cols.iter().enumerate() {
        if name.is_empty() {
            return Err(err(
                file,
                format!("row 1, column {}: empty column name", c + 1),
            ));
        }
        if name.chars().any(char::is_control) {
            return Err(err(
                file,
                format!(
                    "row 1, column {}: column name '{}' contains a control character{}",
                    c + 1,
                    clip(name),
                    if name.contains('\r') {
                        " (carriage returns without line feeds? end lines with \\n or \\r\\n)"
                    } else if name.contains('\t') {
                        " (tab-separated? use commas)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        if let Some(prev) = index.insert(name, c) {
            return Err(err(
                file,
                format!(
                    "row 1, column {}: duplicate column name '{}' (also column {})",
                    c + 1,
                    clip(name),
                    prev + 1
                ),
            ));
        }
    }
    let t_col = *index
        .get("t")
        .ok_or_else(|| err(file, "row 1: no column named 't' (time in seconds)".into()))?;
    // classify columns
    let is_pos = |n: &str| n != "t";
    let mut names: Vec<String> = Vec::new();
    let mut pos: Vec<usize> = Vec::new();
    let mut vel: Vec<Option<usize>> = Vec::new();
    let mut acc: Vec<Option<usize>> = Vec::new();
    let derived = |n: &str| -> bool {
        let base_d = n.strip_suffix("_dd").or_else(|| n.strip_suffix("_d"));
        base_d.is_some_and(|b| index.contains_key(b) && b != "t")
    };
    for (c, n) in cols.iter().enumerate() {
        if is_pos(n) && !derived(n) {
            names.push(n.to_string());
            pos.push(c);
            vel.push(index.get(format!("{n}_d").as_str()).copied());
            acc.push(index.get(format!("{n}_dd").as_str()).copied());
        }
    }
    if pos.is_empty() {
        return Err(err(file, "row 1: no position column besides 't'".into()));
    }
    let all_vel = vel.iter().all(Option::is_some);
    let all_acc = acc.iter().all(Option::is_some);
    let mut t = Vec::new();
    let mut y = Vec::new();
    let mut yd = Vec::new();
    let mut ydd = Vec::new();
    let mut fields: Vec<f64> = vec![0.0; cols.len()];
    let mut pending_blank: Option<usize> = None;
    let mut rows = Vec::new();
    for (row, line) in lines {
        if line.trim().is_empty() {
            pending_blank.get_or_insert(row);
            continue;
        }
        if let Some(b) = pending_blank {
            return Err(err(file, format!("row {b}: empty row inside the data")));
        }
        let mut n = 0;
        for (c, cell) in line.split(',').enumerate() {
            n += 1;
            // longer rows are counted (and rejected below), not stored
            let (Some(col), Some(slot)) = (cols.get(c), fields.get_mut(c)) else {
                continue;
            };
            let cell = cell.trim();
            let v: f64 = cell.parse().map_err(|_| {
                err(
                    file,
                    if cell.is_empty() {
                        format!(
                            "row {row}, column {} ('{}'): missing value",
                            c + 1,
                            clip(col)
                        )
                    } else {
                        format!(
                            "row {row}, column {} ('{}'): '{}' is not a number",
                            c + 1,
                            clip(col),
                            clip(cell)
                        )
                    },
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    file,
                    format!(
                        "row {row}, column {} ('{}'): {} is not a finite number",
                        c + 1,
                        clip(col),
                        clip(cell)
                    ),
                ));
            }
            *slot = v;
        }
        if n != cols.len() {
            return Err(err(
                file,
                format!(
                    "row {row}: {n} fields, but the header has {} columns",
                    cols.len()
                ),
            ));
        }
        // `t_col` and the indices in `pos`, `vel`, `acc` all come from the header scan,
        // so they are below `cols.len() = fields.len()`; NaN (rejected by validation) if not
        let field = |c: usize| fields.get(c).copied().unwrap_or(f64::NAN);
        let tv = field(t_col);
        rows.push(row);
        if let (true, Some(&prev)) = (ordered, t.last()) {
            if tv <= prev {
                return Err(err(
                    file,
                    format!(
                        "row {row}, column {} ('t'): time {tv} is not after the previous {prev}",
                        t_col + 1
                    ),
                ));
            }
        }
        t.push(tv);
        for ((&p, v), a) in pos.iter().zip(&vel).zip(&acc) {
            y.push(field(p));
            if all_vel {
                yd.push(v.map_or(0.0, field));
            }
            if all_acc {
                ydd.push(a.map_or(0.0, field));
            }
        }
    }
    if t.len() < MIN_SAMPLES {
        return Err(err(
            file,
            format!("{} data rows; at least {MIN_SAMPLES} are needed", t.len()),
        ));
    }
    let tr = Trajectory {
        names,
        t,
        y,
        yd: all_vel.then_some(yd),
        ydd: all_acc.then_some(ydd),
    };
    Ok((tr, rows))
}

/// At most 40 characters of user text for a message, control characters escaped (a cell
/// may hold a NUL, a carriage return or a terminal escape sequence).
fn clip(s: &str) -> String {
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i == 40 {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// CSV text: `t`, positions, then `<name>_d` and `<name>_dd` when present.
pub fn to_csv(tr: &Trajectory) -> String {
    let d = tr.dims();
    let mut s = String::with_capacity(tr.len() * (d * 3 + 1) * 12);
    s.push('t');
    for n in &tr.names {
        s.push(',');
        s.push_str(n);
    }
    if tr.yd.is_some() {
        for n in &tr.names {
            s.push_str(&format!(",{n}_d"));
        }
    }
    if tr.ydd.is_some() {
        for n in &tr.names {
            s.push_str(&format!(",{n}_dd"));
        }
    }
    s.push('\n');
    use std::fmt::Write;
    for (k, tk) in tr.t.iter().enumerate() {
        let _ = write!(s, "{tk}");
        for v in [Some(&tr.y), tr.yd.as_ref(), tr.ydd.as_ref()]
            .into_iter()
            .flatten()
        {
            // `get`: an inconsistent hand-made trajectory gives short rows, not a panic
            for x in v.get(k * d..(k + 1) * d).unwrap_or(&[]) {
                let _ = write!(s, ",{x}");
            }
        }
        s.push('\n');
    }
    s
}

/// Writes [`to_csv`] to `path`; the trajectory must be valid ([`Trajectory::validate`]).
pub fn write_csv(path: &Path, tr: &Trajectory) -> Result<()> {
    let name = path.display().to_string();
    tr.validate()
        .map_err(|e| err(&name, format!("not written: {e}")))?;
    fs::write(path, to_csv(tr))
        .map_err(|e| err(&path.display().to_string(), format!("cannot write: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_positions_and_derivatives() {
        let tr = parse_csv("a.csv", "\u{feff}t,x,x_d\n0,1,0\n0.5,2,1\n1,3,2\n").unwrap();
        assert_eq!(tr.names, vec!["x"]);
        assert_eq!(tr.y, vec![1.0, 2.0, 3.0]);
        assert_eq!(tr.yd, Some(vec![0.0, 1.0, 2.0]));
        assert!(tr.ydd.is_none());
    }

    #[test]
    fn errors_name_file_row_and_column() {
        let cases = [
            ("", "empty file"),
            ("t,x\n0,1\n1,2\n", "2 data rows"),
            (
                "t,x\n0,1\n1,abc\n2,3\n",
                "row 3, column 2 ('x'): 'abc' is not a number",
            ),
            (
                "t,x\n0,1\n1,\n2,3\n",
                "row 3, column 2 ('x'): missing value",
            ),
            (
                "t,x\n0,1\n1,NaN\n2,3\n",
                "row 3, column 2 ('x'): NaN is not a finite number",
            ),
            ("t,x\n0,1\n1,inf\n2,3\n", "not a finite number"),
            (
                "t,x\n0,1\n1,2,3\n2,3\n",
                "row 3: 3 fields, but the header has 2",
            ),
            (
                "t,x\n0,1\n0,2\n2,3\n",
                "row 3, column 1 ('t'): time 0 is not after the previous 0",
            ),
            ("x,y\n0,1\n", "no column named 't'"),
            ("t;x\n0;1\n", "not comma-separated"),
            ("t,x,x\n0,1,1\n", "duplicate column name 'x'"),
            ("t\n0\n1\n2\n", "no position column"),
        ];
        for (text, want) in cases {
            let e = parse_csv("demo.csv", text).unwrap_err().to_string();
            assert!(e.starts_with("demo.csv: "), "{e}");
            assert!(e.contains(want), "for {text:?}: got {e:?}, want {want:?}");
        }
    }

    #[test]
    fn round_trip() {
        let mut tr = Trajectory::from_fn(2, 0.1, 1.0, |t, y| {
            y[0] = t;
            y[1] = 1.0 / 3.0 * t;
        })
        .unwrap();
        tr.differentiate(0.1);
        let back = parse_csv("x", &to_csv(&tr)).unwrap();
        assert_eq!(back, tr);
    }
}

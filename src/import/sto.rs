//! OpenSim storage files (`.sto`, `.mot`) as tables of paths.
//!
//! The format (OpenSim's `Storage` and `STOFileAdapter`): header lines, the
//! first of which may be the table's name, `key=value` lines (`version`,
//! `nRows`, `nColumns`, `inDegrees`, `DataType`, ...), a line `endheader`,
//! then one line of tab- (or space-) separated column labels whose first is
//! `time`, then one row of numbers per sample. OpenSim 4 writes full
//! component paths as labels (`/forceset/BIClong`,
//! `/forceset/BIClong/activation`), OpenSim 3 and the analyses short ones
//! (`BIClong`, `BIClong.activation`).
//!
//! `inDegrees=yes` concerns rotational coordinates only; musculotendon
//! lengths (m), excitations and activations (1) are never angles, so the
//! flag is read ([`Storage::in_degrees`]) and does not change those columns.
//!
//! [`Storage::muscle_column`] finds a muscle's column by name (see there);
//! [`Storage::path_with`] turns it into a [`Path::Table`]: a length column
//! with the not-a-knot cubic spline (`interpolation = "cubic"`, so the rate
//! of the length is continuous, as OpenSim splines storage data before it
//! uses it), an excitation or activation column linearly (bounded inputs
//! that may step). `interpolation = "..."` beside `sto` overrides it.

use crate::curves::Interpolation;
use crate::error::{Error, Result};
use crate::paths::Path;

/// What a column is looked up for: it decides which label suffixes match.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// A musculotendon length [m] (MuscleAnalysis `*_Length.sto`).
    Length,
    /// An excitation (control) [1] (CMC `*_controls.sto`, a controls file).
    Excitation,
    /// An activation [1] (static optimisation `*_activation.sto`, states files).
    Activation,
}

impl Quantity {
    /// How a column of this quantity is interpolated unless the spec says
    /// otherwise: lengths (sampled kinematics) by the cubic spline,
    /// excitations and activations linearly.
    pub fn default_interpolation(self) -> Interpolation {
        match self {
            Quantity::Length => Interpolation::Cubic,
            Quantity::Excitation | Quantity::Activation => Interpolation::Linear,
        }
    }

    /// The label suffixes that name this quantity of a muscle (besides the bare name).
    fn suffixes(self) -> &'static [&'static str] {
        match self {
            Quantity::Length => &["/length", ".length"],
            Quantity::Excitation => &["/excitation", ".excitation"],
            Quantity::Activation => &["/activation", ".activation"],
        }
    }
}

/// One storage file: its header, labels and columns.
#[derive(Debug, Clone, PartialEq)]
pub struct Storage {
    /// Where it was read from (for messages).
    pub source: String,
    /// `inDegrees` from the header (`false` if absent).
    pub in_degrees: bool,
    /// Column labels after `time`.
    pub labels: Vec<String>,
    /// Sample times [s], strictly increasing.
    pub time: Vec<f64>,
    /// One column per label.
    pub columns: Vec<Vec<f64>>,
    /// Line of the label row (1-based), for messages.
    pub label_line: usize,
}

fn err(source: &str, line: usize, msg: String) -> Error {
    Error::setting(source, format!("line {line}: {msg}"))
}

/// Reads a `.sto`/`.mot` file.
pub fn read_storage(path: impl AsRef<std::path::Path>) -> Result<Storage> {
    let path = path.as_ref();
    let text = crate::error::read_text(path)?;
    parse_storage(&text, &path.display().to_string())
}

/// Parses storage text; `source` names it in messages.
pub fn parse_storage(text: &str, source: &str) -> Result<Storage> {
    let lines: Vec<&str> = text.lines().collect();
    let end = lines
        .iter()
        .position(|l| l.trim().eq_ignore_ascii_case("endheader"))
        .ok_or_else(|| {
            err(
                source,
                1,
                "no `endheader` line: not an OpenSim storage file (.sto/.mot)".into(),
            )
        })?;
    let mut in_degrees = false;
    for (k, l) in lines[..end].iter().enumerate() {
        if let Some((key, v)) = l.split_once('=') {
            if key.trim() == "inDegrees" {
                in_degrees = match v.trim().to_ascii_lowercase().as_str() {
                    "yes" | "true" => true,
                    "no" | "false" => false,
                    other => {
                        return Err(err(
                            source,
                            k + 1,
                            format!("inDegrees: expected yes or no, got `{other}`"),
                        ))
                    }
                }
            }
        }
    }
    let mut k = end + 1;
    while k < lines.len() && lines[k].trim().is_empty() {
        k += 1;
    }
    let label_line = k + 1;
    let head: Vec<&str> = lines
        .get(k)
        .ok_or_else(|| {
            err(
                source,
                label_line,
                "no column labels after `endheader`".into(),
            )
        })?
        .split(['\t', ' ', ','])
        .filter(|s| !s.is_empty())
        .collect();
    if head.first().map(|s| s.to_ascii_lowercase()) != Some("time".into()) {
        return Err(err(
            source,
            label_line,
            format!(
                "the first column label must be `time`, got `{}`",
                head.first().unwrap_or(&"")
            ),
        ));
    }
    let labels: Vec<String> = head[1..].iter().map(|s| s.to_string()).collect();
    let mut time = Vec::new();
    let mut columns = vec![Vec::new(); labels.len()];
    for (j, l) in lines.iter().enumerate().skip(k + 1) {
        if l.trim().is_empty() {
            continue;
        }
        let line = j + 1;
        let cells: Vec<&str> = l
            .split(['\t', ' ', ','])
            .filter(|s| !s.is_empty())
            .collect();
        if cells.len() != head.len() {
            return Err(err(
                source,
                line,
                format!("{} values, but {} column labels", cells.len(), head.len()),
            ));
        }
        for (c, cell) in cells.iter().enumerate() {
            let v: f64 = cell.parse().map_err(|_| {
                err(
                    source,
                    line,
                    format!("column `{}`: expected a number, got `{cell}`", head[c]),
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    source,
                    line,
                    format!(
                        "column `{}`: the value is {v}, not a finite number",
                        head[c]
                    ),
                ));
            }
            if c == 0 {
                if let Some(&prev) = time.last() {
                    if v <= prev {
                        return Err(err(
                            source,
                            line,
                            format!("time {v} does not increase (previous row: {prev})"),
                        ));
                    }
                }
                time.push(v);
            } else {
                columns[c - 1].push(v);
            }
        }
    }
    if time.is_empty() {
        return Err(err(source, label_line, "no data rows".into()));
    }
    Ok(Storage {
        source: source.to_string(),
        in_degrees,
        labels,
        time,
        columns,
        label_line,
    })
}

impl Storage {
    /// The column of `muscle`'s `quantity`. Tried in this order, the first
    /// rule that matches exactly one label wins: the label is the name
    /// (`BIClong`); its last path element is the name (`/forceset/BIClong`);
    /// it is the name with the quantity's suffix (`BIClong/activation`,
    /// `/forceset/BIClong/activation`, `BIClong.activation`). A muscle with
    /// no column, or with two under the same rule, is an error naming the
    /// file and the muscle.
    pub fn muscle_column(&self, muscle: &str, quantity: Quantity) -> Result<usize> {
        let last = |l: &str| l.rsplit('/').next().unwrap_or(l).to_string();
        let rules: [&dyn Fn(&str) -> bool; 3] = [
            &|l: &str| l == muscle,
            &|l: &str| l.contains('/') && last(l) == muscle,
            &|l: &str| {
                quantity.suffixes().iter().any(|s| {
                    l.strip_suffix(s)
                        .is_some_and(|head| head == muscle || last(head) == muscle)
                })
            },
        ];
        for rule in rules {
            let hits: Vec<usize> = (0..self.labels.len())
                .filter(|&c| rule(&self.labels[c]))
                .collect();
            match hits.as_slice() {
                [] => continue,
                [c] => return Ok(*c),
                many => {
                    return Err(err(
                        &self.source,
                        self.label_line,
                        format!(
                            "muscle `{muscle}`: several columns match ({})",
                            many.iter()
                                .map(|&c| self.labels[c].as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ))
                }
            }
        }
        Err(err(
            &self.source,
            self.label_line,
            format!(
                "muscle `{muscle}` has no {} column (looked for `{muscle}`, `/forceset/{muscle}`{}; the file has: {})",
                match quantity {
                    Quantity::Length => "length",
                    Quantity::Excitation => "excitation",
                    Quantity::Activation => "activation",
                },
                quantity
                    .suffixes()
                    .iter()
                    .map(|s| format!(", `{muscle}{s}`"))
                    .collect::<String>(),
                self.labels.join(", ")
            ),
        ))
    }

    /// Checks that the file's time range covers `[0, duration]`.
    pub fn check_covers(&self, duration: f64) -> Result<()> {
        let (t0, t1) = (self.time[0], *self.time.last().unwrap());
        let tol = 1e-9 * duration.abs().max(1.0);
        if t0 > tol || t1 < duration - tol {
            return Err(err(
                &self.source,
                self.label_line + 1,
                format!(
                    "the time range [{t0}, {t1}] s does not cover the protocol [0, {duration}] s"
                ),
            ));
        }
        Ok(())
    }

    /// `muscle`'s column as a table path (see [`Storage::muscle_column`])
    /// with the given interpolation (the spec's, else
    /// [`Quantity::default_interpolation`]).
    pub fn path_with(
        &self,
        muscle: &str,
        quantity: Quantity,
        interpolation: Interpolation,
    ) -> Result<Path> {
        let c = self.muscle_column(muscle, quantity)?;
        Ok(Path::Table {
            t: self.time.clone(),
            values: self.columns[c].clone(),
            interpolation,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bounded fuzzing of the reader (issue 28): random bytes and byte-level
    /// mutations of a storage file give an error or a table, never a panic;
    /// the count of cases is printed.
    #[test]
    fn fuzz_parse_storage_never_panics() {
        use proptest::prelude::*;
        use proptest::test_runner::{Config, TestRunner};
        let mut runner = TestRunner::new(Config {
            cases: 400,
            failure_persistence: None,
            ..Config::default()
        });
        let strat = (
            proptest::collection::vec(any::<u8>(), 0..300),
            proptest::collection::vec((any::<usize>(), any::<u8>(), 0u8..3), 0..8),
            any::<bool>(),
        );
        let n = std::cell::Cell::new(0u32);
        runner
            .run(&strat, |(noise, edits, from_sto)| {
                n.set(n.get() + 1);
                let mut b: Vec<u8> = if from_sto {
                    STO.as_bytes().to_vec()
                } else {
                    noise.clone()
                };
                for (at, byte, op) in edits {
                    if b.is_empty() {
                        b.push(byte);
                        continue;
                    }
                    let k = at % b.len();
                    match op {
                        0 => b[k] = byte,
                        1 => b.insert(k, byte),
                        _ => b.truncate(k),
                    }
                }
                let text = String::from_utf8_lossy(&b);
                let r = std::panic::catch_unwind(|| parse_storage(&text, "fuzz.sto").is_ok());
                prop_assert!(r.is_ok(), "parse_storage panicked on {:?}", text);
                Ok(())
            })
            .unwrap();
        eprintln!("fuzz sto: {} cases, 0 panics", n.get());
    }

    const STO: &str = "Length\nversion=1\nnRows=3\nnColumns=4\ninDegrees=yes\nendheader\n\
time\t/forceset/BIClong\tBICshort\t/forceset/TRIlong/activation\n\
0\t0.3\t0.2\t0.1\n0.5\t0.31\t0.21\t0.2\n1\t0.32\t0.22\t0.3\n";

    #[test]
    fn reads_header_and_matches_names() {
        let s = parse_storage(STO, "x.sto").unwrap();
        assert!(s.in_degrees);
        assert_eq!(s.time, vec![0.0, 0.5, 1.0]);
        assert_eq!(s.muscle_column("BIClong", Quantity::Length).unwrap(), 0);
        assert_eq!(s.muscle_column("BICshort", Quantity::Length).unwrap(), 1);
        assert_eq!(s.muscle_column("TRIlong", Quantity::Activation).unwrap(), 2);
        let e = s
            .muscle_column("TRIlong", Quantity::Excitation)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("x.sto") && e.contains("`TRIlong`") && e.contains("line 7"),
            "{e}"
        );
        s.check_covers(1.0).unwrap();
        let e = s.check_covers(1.5).unwrap_err().to_string();
        assert!(e.contains("does not cover") && e.contains("1.5"), "{e}");
    }

    #[test]
    fn nan_and_non_increasing_time_are_errors() {
        let e = parse_storage(&STO.replace("0.21", "NaN"), "x.sto")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 9") && e.contains("BICshort") && e.contains("finite"),
            "{e}"
        );
        let e = parse_storage(&STO.replace("\n1\t", "\n0.5\t"), "x.sto")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 10") && e.contains("does not increase"),
            "{e}"
        );
        let e = parse_storage("time\tA\n0\t1\n", "y.sto")
            .unwrap_err()
            .to_string();
        assert!(e.contains("y.sto") && e.contains("endheader"), "{e}");
    }

    #[test]
    fn bad_cell_names_line_and_column() {
        let e = parse_storage(&STO.replace("0.21", "abc"), "x.sto")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 9") && e.contains("BICshort"), "{e}");
    }
}

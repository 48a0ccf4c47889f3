//! What stops `sionne report`: each one line naming the option or the file (and line)
//! and what is wrong; `main` prints it after `sionne: ` and exits with code 1.

use super::charts::ChartError;
use std::fmt;
use std::path::PathBuf;

/// A failure of a report, one line when displayed.
#[derive(Debug)]
pub enum StudyError {
    /// `--thresholds` empty.
    NoThresholds,
    /// A threshold that is not a positive number.
    Threshold(f64),
    /// `--density` not a positive number.
    Density(f64),
    /// `--sweeps` without a folder.
    NoSweeps,
    /// The sweep folder is not a folder.
    NotFolder(PathBuf),
    /// A file of the sweep is not there.
    NotFound(PathBuf),
    /// A file or folder cannot be read, written or made.
    File {
        /// The path.
        path: PathBuf,
        /// `"cannot read"`, `"cannot write"` or `"cannot create"`.
        doing: &'static str,
        /// The system's error.
        source: std::io::Error,
    },
    /// A file of the sweep is not what it should hold.
    Table {
        /// The file.
        path: PathBuf,
        /// The fault and its line.
        fault: TableFault,
    },
    /// A chart cannot be drawn or written.
    Chart(ChartError),
}

/// What is wrong in a file of a sweep, and on which line (1-based; None: the whole file).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TableFault {
    /// The line, 1-based.
    pub line: Option<usize>,
    /// What is wrong.
    pub why: TableProblem,
}

/// What is wrong in a file of a sweep.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TableProblem {
    /// The parser's message (TOML, JSON), on one line.
    Parse(String),
    /// A `sweep.toml` key that must be a string.
    NotString {
        /// The key.
        key: String,
        /// The TOML type found.
        found: &'static str,
    },
    /// A `kind` this version does not know.
    UnknownKind(String),
    /// `[set]` is not a table.
    SetNotTable(&'static str),
    /// `results.jsonl` without a case.
    NoCases,
    /// `cases.json` is not a list of cases.
    NotCaseList,
    /// A CSV file without a header.
    NoHeader,
    /// A CSV header without a column.
    NoColumn(&'static str),
    /// A CSV row without its numbers (`header` columns).
    ExpectedNumbers(usize),
    /// A `plan_view.csv` row without its fields (`header` columns).
    ExpectedFields(usize),
}

impl TableFault {
    /// A fault of the whole file.
    #[must_use]
    pub fn file(why: TableProblem) -> TableFault {
        TableFault { line: None, why }
    }

    /// A fault of line `line` (1-based).
    #[must_use]
    pub fn line(line: usize, why: TableProblem) -> TableFault {
        TableFault {
            line: Some(line),
            why,
        }
    }

    /// The fault in the file `path`.
    #[must_use]
    pub fn of(self, path: impl Into<PathBuf>) -> StudyError {
        StudyError::Table {
            path: path.into(),
            fault: self,
        }
    }
}

impl fmt::Display for TableProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TableProblem::Parse(m) => f.write_str(m),
            TableProblem::NotString { key, found } => {
                write!(f, "`{key}` must be a string, not {found}")
            }
            TableProblem::UnknownKind(k) => {
                write!(f, "unknown kind \"{k}\" (reference, accuracy or stability)")
            }
            TableProblem::SetNotTable(found) => write!(f, "[set] must be a table, not {found}"),
            TableProblem::NoCases => f.write_str("no cases"),
            TableProblem::NotCaseList => f.write_str("not a list of cases with a \"case\" id"),
            TableProblem::NoHeader => f.write_str("empty (no header)"),
            TableProblem::NoColumn(name) => write!(f, "no column `{name}` in the header"),
            TableProblem::ExpectedNumbers(n) => write!(f, "expected {n} numbers"),
            TableProblem::ExpectedFields(n) => {
                write!(f, "expected {n} fields (u, v may be empty)")
            }
        }
    }
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StudyError::NoThresholds => f.write_str("--thresholds: give at least one threshold"),
            StudyError::Threshold(t) => write!(f, "--thresholds: {t} is not a positive number"),
            StudyError::Density(d) => {
                write!(f, "--density {d}: must be a positive density in kg/m³")
            }
            StudyError::NoSweeps => f.write_str("--sweeps: give at least one sweep folder"),
            StudyError::NotFolder(p) => write!(f, "{}: not a folder", p.display()),
            StudyError::NotFound(p) => write!(f, "{}: not found", p.display()),
            StudyError::File {
                path,
                doing,
                source,
            } => write!(f, "{}: {doing}: {source}", path.display()),
            StudyError::Table { path, fault } => match fault.line {
                Some(line) => write!(f, "{}:{line}: {}", path.display(), fault.why),
                None => write!(f, "{}: {}", path.display(), fault.why),
            },
            StudyError::Chart(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for StudyError {}

impl From<ChartError> for StudyError {
    fn from(e: ChartError) -> Self {
        StudyError::Chart(e)
    }
}

impl From<StudyError> for crate::error::Error {
    fn from(e: StudyError) -> Self {
        crate::error::Error::Layer(Box::new(e))
    }
}

#[cfg(test)]
mod tests {
    use super::{TableFault, TableProblem};

    #[test]
    fn a_fault_names_the_file_and_its_line() {
        let e = TableFault::line(3, TableProblem::ExpectedNumbers(7)).of("d/force_chains.csv");
        assert_eq!(e.to_string(), "d/force_chains.csv:3: expected 7 numbers");
        let e = TableFault::file(TableProblem::NoColumn("x_m")).of("d/plan_view.csv");
        assert_eq!(
            e.to_string(),
            "d/plan_view.csv: no column `x_m` in the header"
        );
    }
}

//! Results files: one `TrialReport` as one JSON line per trial (`results.jsonl`).
//!
//! Reading is strict in the middle and lenient at the end: a line that is not a trial result is an
//! error naming the file and the line, except an unterminated last line (a crash mid-write), which
//! is ignored with a warning. Appending first repairs the tail so that every line stays whole: an
//! unterminated tail that is not a result is truncated away (it never was a result); an
//! unterminated tail that *is* a result is kept and terminated with a newline.

use super::CampaignError;
use alight_harness::report::TrialReport;
use std::fs::{File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};

/// One result read from a file.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// 1-based line number in the file.
    pub line: usize,
    /// The trial.
    pub report: TrialReport,
    /// The line as it is in the file (without the newline and surrounding whitespace). Copied
    /// as it is by a merge, so that a result's numbers are always parsed from the text first
    /// written (serde_json's float parsing is not guaranteed to round-trip every last bit).
    pub text: String,
}

/// How a results file ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tail {
    /// Empty, or the last line ends with a newline.
    Clean,
    /// The last line is a valid result but has no newline.
    MissingNewline,
    /// The last line has no newline and is not a result (a write cut short): its bytes start at
    /// `offset`.
    Partial {
        /// Byte offset of the partial line.
        offset: u64,
        /// Its 1-based line number.
        line: usize,
    },
}

/// The content of a results file.
#[derive(Debug, Clone, PartialEq)]
pub struct Loaded {
    /// The results, in file order.
    pub records: Vec<Record>,
    /// How the file ends.
    pub tail: Tail,
}

/// Reads a results file. Blank lines are skipped; a complete line that is not a trial result is an
/// error naming the file and line; an unterminated last line that is not a result is reported as
/// [`Tail::Partial`] (the caller warns).
pub fn read_results(path: &Path) -> Result<Loaded, CampaignError> {
    let bytes = std::fs::read(path)
        .map_err(|e| CampaignError::new(format!("cannot read {}: {e}", path.display())))?;
    parse_results(path, &bytes)
}

/// [`read_results`] on bytes already read; `path` only names the file in errors.
pub fn parse_results(path: &Path, bytes: &[u8]) -> Result<Loaded, CampaignError> {
    let mut records = Vec::new();
    let mut tail = Tail::Clean;
    let mut start = 0usize;
    let mut line_no = 0usize;
    while start < bytes.len() {
        line_no += 1;
        let (end, next, terminated) = match bytes[start..].iter().position(|&b| b == b'\n') {
            Some(i) => (start + i, start + i + 1, true),
            None => (bytes.len(), bytes.len(), false),
        };
        let raw = &bytes[start..end];
        let parsed = std::str::from_utf8(raw)
            .map_err(|e| e.to_string())
            .and_then(|text| {
                let text = text.trim();
                if text.is_empty() {
                    Ok(None)
                } else {
                    serde_json::from_str::<TrialReport>(text)
                        .map(|r| Some((r, text.to_string())))
                        .map_err(|e| e.to_string())
                }
            });
        match parsed {
            Ok(None) => {}
            Ok(Some((report, text))) => {
                records.push(Record {
                    line: line_no,
                    report,
                    text,
                });
                if !terminated {
                    tail = Tail::MissingNewline;
                }
            }
            Err(_) if !terminated => {
                tail = Tail::Partial {
                    offset: start as u64,
                    line: line_no,
                };
            }
            Err(e) => {
                return Err(CampaignError::new(format!(
                    "{}:{line_no}: not a trial result: {e}",
                    path.display()
                )));
            }
        }
        start = next;
    }
    Ok(Loaded { records, tail })
}

/// Appends whole lines to a results file, one `write` of line + newline at a time. If a write
/// fails, the file is cut back to its previous length so that no partial line stays in it.
#[derive(Debug)]
pub struct Appender {
    file: File,
    len: u64,
    path: PathBuf,
}

impl Appender {
    /// Opens (creating it if needed) `path` for appending, after repairing `tail` as
    /// [`read_results`] found it. Returns a note on stderr-worthy repairs.
    pub fn open(path: &Path, tail: Tail) -> Result<(Appender, Option<String>), CampaignError> {
        let err =
            |e: io::Error| CampaignError::new(format!("cannot write {}: {e}", path.display()));
        let mut file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path)
            .map_err(err)?;
        let note = match tail {
            Tail::Clean => None,
            Tail::MissingNewline => {
                file.write_all(b"\n").map_err(err)?;
                Some(format!(
                    "{}: the last line had no newline; added one",
                    path.display()
                ))
            }
            Tail::Partial { offset, line } => {
                let len = file.metadata().map_err(err)?.len();
                file.set_len(offset).map_err(err)?;
                Some(format!(
                    "{}:{line}: ignoring a partial last line (a write cut short?): removed its {} \
                     bytes before appending",
                    path.display(),
                    len.saturating_sub(offset)
                ))
            }
        };
        let len = file.metadata().map_err(err)?.len();
        Ok((
            Appender {
                file,
                len,
                path: path.to_path_buf(),
            },
            note,
        ))
    }

    /// Appends `line` (which must not contain a newline) and a newline, and flushes.
    pub fn append(&mut self, line: &str) -> io::Result<()> {
        debug_assert!(!line.contains('\n'));
        let mut buf = Vec::with_capacity(line.len() + 1);
        buf.extend_from_slice(line.as_bytes());
        buf.push(b'\n');
        match self.file.write_all(&buf).and_then(|()| self.file.flush()) {
            Ok(()) => {
                self.len += buf.len() as u64;
                Ok(())
            }
            Err(e) => {
                // Never leave a partial line behind: cut back to the last whole line.
                let _ = self.file.set_len(self.len);
                Err(e)
            }
        }
    }

    /// Asks the OS to put the file on disk.
    pub fn sync(&self) -> io::Result<()> {
        self.file.sync_data()
    }

    /// The file appended to.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Whether two reports are the same result: equal in every field but the wall-clock time.
pub fn same_result(a: &TrialReport, b: &TrialReport) -> bool {
    let mut b = b.clone();
    b.wall_time_s = a.wall_time_s;
    *a == b
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::campaign::testing::{fake_report, TempDir};

    fn line(seed: u64) -> String {
        serde_json::to_string(&fake_report("s", seed)).unwrap()
    }

    #[test]
    fn reads_lines_blank_lines_and_tails() {
        let p = Path::new("r.jsonl");
        let text = format!("{}\n\n{}\n", line(1), line(2));
        let l = parse_results(p, text.as_bytes()).unwrap();
        assert_eq!(l.records.len(), 2);
        assert_eq!(l.records[1].line, 3);
        assert_eq!(l.records[1].report, fake_report("s", 2));
        assert_eq!(l.tail, Tail::Clean);

        let text = format!("{}\n{}", line(1), line(2));
        let l = parse_results(p, text.as_bytes()).unwrap();
        assert_eq!(l.records.len(), 2);
        assert_eq!(l.tail, Tail::MissingNewline);

        let full = format!("{}\n", line(1));
        let text = format!("{full}{}", &line(2)[..20]);
        let l = parse_results(p, text.as_bytes()).unwrap();
        assert_eq!(l.records.len(), 1);
        assert_eq!(
            l.tail,
            Tail::Partial {
                offset: full.len() as u64,
                line: 2
            }
        );

        assert_eq!(parse_results(p, b"").unwrap().records.len(), 0);
        // Invalid UTF-8 in a cut-short tail is a partial line too.
        let mut bytes = full.clone().into_bytes();
        bytes.extend_from_slice(&[0xff, 0x00, 0x00]);
        let l = parse_results(p, &bytes).unwrap();
        assert!(matches!(l.tail, Tail::Partial { line: 2, .. }));
    }

    #[test]
    fn garbage_in_the_middle_names_file_and_line() {
        let p = Path::new("dir/r.jsonl");
        for bad in ["{\"scenario\": 3}", "hello", "{}", "[1,2]"] {
            let text = format!("{}\n{bad}\n{}\n", line(1), line(2));
            let e = parse_results(p, text.as_bytes()).unwrap_err();
            assert!(e.to_string().contains("dir/r.jsonl:2:"), "{e}");
        }
        // A complete (newline-terminated) last line that is not a result is garbage, not a crash.
        let text = format!("{}\nnot json\n", line(1));
        let e = parse_results(p, text.as_bytes()).unwrap_err();
        assert!(e.to_string().contains("r.jsonl:2:"), "{e}");
        let e = read_results(Path::new("/nonexistent/alight/r.jsonl")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/alight/r.jsonl"), "{e}");
    }

    #[test]
    fn appender_repairs_the_tail_and_writes_whole_lines() {
        let dir = TempDir::new("appender");
        let path = dir.path().join("results.jsonl");
        let kept = format!("{}\n{}\n", line(1), line(2));

        // A partial tail is removed, whole lines are kept byte for byte.
        std::fs::write(&path, format!("{kept}{}", &line(3)[..17])).unwrap();
        let loaded = read_results(&path).unwrap();
        let (mut app, note) = Appender::open(&path, loaded.tail).unwrap();
        assert!(note.unwrap().contains("partial last line"));
        app.append(&line(4)).unwrap();
        drop(app);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, format!("{kept}{}\n", line(4)));

        // A valid unterminated tail is kept and terminated.
        std::fs::write(&path, format!("{kept}{}", line(3))).unwrap();
        let loaded = read_results(&path).unwrap();
        assert_eq!(loaded.records.len(), 3);
        let (mut app, note) = Appender::open(&path, loaded.tail).unwrap();
        assert!(note.unwrap().contains("no newline"));
        app.append(&line(4)).unwrap();
        app.sync().unwrap();
        assert_eq!(app.path(), path.as_path());
        drop(app);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, format!("{kept}{}\n{}\n", line(3), line(4)));
        assert_eq!(read_results(&path).unwrap().records.len(), 4);
    }

    #[test]
    fn same_result_ignores_wall_time_only() {
        let a = fake_report("s", 5);
        let mut b = a.clone();
        b.wall_time_s += 1.0;
        assert!(same_result(&a, &b));
        b.sim_time_s += 1.0;
        assert!(!same_result(&a, &b));
    }
}

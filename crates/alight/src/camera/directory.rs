//! `--camera dir:PATH`: a directory of frames (PNG, JPEG, PGM) with their exposure times, played
//! back in real time (the `--speed` clock) from the start of the flight: the first frame at once,
//! each next one as far after it as their timestamps say.
//!
//! Timestamps: from `frames.csv` in the directory when it exists — a row per frame, `file` and
//! `time` (a header line is skipped; a time with a decimal point is seconds, a whole number
//! nanoseconds) — or else from each file's name: its stem's last run of digits, in nanoseconds
//! (what ROS image extractors and the EuRoC layout write). A frame that cannot be read, or is not
//! the calibration's size, is skipped with a message naming it; the rest play on.

use super::{CameraSource, Capture};
use crate::realtime::ScaledClock;
use alight_mission::companion::Exposure;
use alight_msgs::Time;
use alight_vision::FisheyeCamera;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The frames and where playback is.
pub struct Directory {
    frames: Vec<(i64, PathBuf)>,
    next: usize,
    start: Option<Time>,
    size: (u32, u32),
}

const IMAGE_EXTENSIONS: [&str; 4] = ["png", "jpg", "jpeg", "pgm"];

/// A timestamp: seconds with a decimal point, or whole nanoseconds.
fn parse_time_ns(text: &str) -> Option<i64> {
    let t = text.trim();
    if t.contains('.') {
        let s: f64 = t.parse().ok()?;
        (s.is_finite() && s >= 0.0).then(|| (s * 1e9).round() as i64)
    } else {
        t.parse().ok()
    }
}

/// The stem's last run of digits as nanoseconds.
fn stem_time_ns(path: &Path) -> Option<i64> {
    let stem = path.file_stem()?.to_str()?;
    let end = stem.rfind(|c: char| c.is_ascii_digit())? + 1;
    let start = stem[..end]
        .rfind(|c: char| !c.is_ascii_digit())
        .map_or(0, |i| i + 1);
    stem[start..end].parse().ok()
}

impl Directory {
    /// The frames in `dir` for `camera` (module docs); an error names what is missing.
    pub fn open(dir: &Path, camera: &FisheyeCamera) -> Result<Self, String> {
        let shown = dir.display();
        let listing = std::fs::read_dir(dir).map_err(|e| format!("--camera dir:{shown}: {e}"))?;
        let csv_path = dir.join("frames.csv");
        let mut frames = Vec::new();
        if csv_path.exists() {
            let mut reader = csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .from_path(&csv_path)
                .map_err(|e| format!("{}: {e}", csv_path.display()))?;
            for (row, record) in reader.records().enumerate() {
                let record = record.map_err(|e| format!("{}: {e}", csv_path.display()))?;
                let (Some(file), Some(time)) = (record.get(0), record.get(1)) else {
                    return Err(format!(
                        "{} row {}: expected `file,time`",
                        csv_path.display(),
                        row + 1
                    ));
                };
                match parse_time_ns(time) {
                    Some(t) => frames.push((t, dir.join(file.trim()))),
                    // A header line.
                    None if row == 0 => {}
                    None => {
                        return Err(format!(
                            "{} row {}: `{time}` is not a time (seconds with a decimal point, or nanoseconds)",
                            csv_path.display(),
                            row + 1
                        ))
                    }
                }
            }
        } else {
            for entry in listing {
                let path = entry
                    .map_err(|e| format!("--camera dir:{shown}: {e}"))?
                    .path();
                let is_image = path
                    .extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
                if !is_image {
                    continue;
                }
                let t = stem_time_ns(&path).ok_or_else(|| {
                    format!(
                        "{}: no timestamp in the name (its last digits, in ns) and no frames.csv in {shown}",
                        path.display()
                    )
                })?;
                frames.push((t, path));
            }
        }
        if frames.is_empty() {
            return Err(format!("--camera dir:{shown}: no frames (PNG, JPEG, PGM)"));
        }
        frames.sort();
        Ok(Directory {
            frames,
            next: 0,
            start: None,
            size: (camera.width(), camera.height()),
        })
    }
}

impl CameraSource for Directory {
    fn next_capture(&mut self, clock: &ScaledClock) -> Result<Option<Capture>, String> {
        let Some((t, path)) = self.frames.get(self.next) else {
            return Ok(None);
        };
        let start = *self.start.get_or_insert_with(|| clock.now());
        let first = self.frames[0].0;
        let due = start + Time::from_nanos(t - first);
        let now = clock.now();
        if now < due {
            // Wait in slices so the thread can be stopped.
            let wait = (due - now).as_secs_f64().min(0.1);
            std::thread::sleep(Duration::from_secs_f64(wait.max(0.0)));
            return Ok(Some(Capture::Idle));
        }
        self.next += 1;
        let image = match image::open(path) {
            Ok(i) => i.into_luma8(),
            Err(e) => {
                return Ok(Some(Capture::Skipped(format!(
                    "{}: cannot read: {e}",
                    path.display()
                ))))
            }
        };
        if (image.width(), image.height()) != self.size {
            return Ok(Some(Capture::Skipped(format!(
                "{}: {}×{}, the camera is {}×{}",
                path.display(),
                image.width(),
                image.height(),
                self.size.0,
                self.size.1
            ))));
        }
        Ok(Some(Capture::Image {
            exposure: Exposure::CompanionClock(due),
            image,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_from_names_and_text() {
        assert_eq!(
            stem_time_ns(Path::new("a/1500000000123456789.png")),
            Some(1_500_000_000_123_456_789)
        );
        assert_eq!(stem_time_ns(Path::new("frame_000120.pgm")), Some(120));
        assert_eq!(stem_time_ns(Path::new("frame.png")), None);
        assert_eq!(parse_time_ns("1.5"), Some(1_500_000_000));
        assert_eq!(parse_time_ns(" 42 "), Some(42));
        assert_eq!(parse_time_ns("time"), None);
        assert_eq!(parse_time_ns("-1.0"), None);
    }
}

//! `alight eval vision --misses DIR`: every missed or wrongly detected frame as a PNG, and one
//! CSV row per such frame with what was drawn and the detector's diagnosis (`misses.csv`).

use alight_harness::eval_vision::{FrameRecord, Outcome};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes the misses of an evaluation into a directory.
pub struct MissWriter {
    dir: PathBuf,
    csv: BufWriter<File>,
    width: u32,
    height: u32,
    /// The first write error; later frames are skipped once one happened.
    failed: Option<String>,
    /// Frames written.
    pub written: u64,
}

impl MissWriter {
    /// Create `dir` (and parents) and its `misses.csv`.
    pub fn create(dir: &Path, width: u32, height: u32) -> Result<Self, String> {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let path = dir.join("misses.csv");
        let file =
            File::create(&path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
        let mut csv = BufWriter::new(file);
        writeln!(
            csv,
            "frame,outcome,height_m,off_nadir_deg,tilt_deg,ground,gain,distractors,\
             in_view_fraction,truth_u,truth_v,ring_diameter_px,detected_u,detected_v,diagnosis,\
             arena_shadows,structure_shadow_fraction,range_m,blur_px,ring_minor_px"
        )
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        Ok(MissWriter {
            dir: dir.to_path_buf(),
            csv,
            width,
            height,
            failed: None,
            written: 0,
        })
    }

    /// Record `rec` if it is a miss or a false positive.
    pub fn frame(&mut self, rec: &FrameRecord, image: &[u8]) {
        if self.failed.is_some() || matches!(rec.outcome, Outcome::Hit | Outcome::TrueNegative) {
            return;
        }
        if let Err(e) = self.write(rec, image) {
            self.failed = Some(e);
        }
    }

    fn write(&mut self, rec: &FrameRecord, image: &[u8]) -> Result<(), String> {
        let png = self.dir.join(format!("frame_{:05}.png", rec.index));
        let buf = image::GrayImage::from_raw(self.width, self.height, image.to_vec())
            .ok_or_else(|| "frame buffer does not match the camera size".to_string())?;
        buf.save(&png)
            .map_err(|e| format!("cannot write {}: {e}", png.display()))?;
        let opt = |v: Option<f64>| v.map_or_else(String::new, |x| format!("{x:.2}"));
        let (tu, tv, td) = match rec.truth {
            Some((c, d)) => (Some(c[0]), Some(c[1]), Some(d)),
            None => (None, None, None),
        };
        writeln!(
            self.csv,
            "{},{:?},{:.3},{:.1},{:.1},{:?},{:.2},{},{:.3},{},{},{},{},{},\"{}\",{},{:.3},{:.3},{:.1},{}",
            rec.index,
            rec.outcome,
            rec.height_m,
            rec.off_nadir_deg,
            rec.tilt_deg,
            rec.ground,
            rec.gain,
            rec.distractors,
            rec.in_view_fraction,
            opt(tu),
            opt(tv),
            opt(td),
            opt(rec.detected_px.map(|p| p[0])),
            opt(rec.detected_px.map(|p| p[1])),
            rec.diagnosis(),
            rec.arena_shadows,
            rec.structure_shadow_fraction,
            rec.range_m,
            rec.blur_px,
            opt(rec.ring_minor_px)
        )
        .map_err(|e| format!("cannot write misses.csv: {e}"))?;
        self.written += 1;
        Ok(())
    }

    /// Flush the CSV; the first error of the run, if any.
    pub fn finish(mut self) -> Result<u64, String> {
        if let Some(e) = self.failed {
            return Err(e);
        }
        self.csv
            .flush()
            .map_err(|e| format!("cannot write misses.csv: {e}"))?;
        Ok(self.written)
    }
}

//! The flight log of a flight through MAVLink (`alight fly --log FILE.mcap`): the same
//! `/alight/input` and `/alight/output` channels a simulated trial records, so `alight replay`
//! re-runs the stack on it the same way, and `/mavlink/clock` (the TIMESYNC offset, the
//! autopilot's boot on the stack's clock, reboots) so the log can be aligned with the autopilot's
//! own. The metadata says `source = mavlink`, the autopilot, what alight sent and the wall-clock
//! start (UNIX ns). Every companion period is an input; an output only where the pilot ran
//! (while commanding): replay runs the state source alone on the others.
//!
//! No world here: no truth, no scene. Writing allocates inside the MCAP writer: the recorder is
//! an `Option` the loop skips when no log is asked for.

use crate::record::{empty_input, fill_input, output_msg, trial_metadata, RecordOptions};
use crate::scenario::Scenario;
use alight_log::messages::{ClockMsg, InputMsg};
use alight_log::{LogError, LogWriter, Topic};
use alight_mavlink::{AutopilotKind, ClockSync};
use alight_mission::companion::CompanionIo;
use alight_mission::UavSensors;
use alight_msgs::Time;
use std::path::Path;

/// The recorder of a MAVLink flight.
pub struct FieldRecorder {
    log: LogWriter<std::io::BufWriter<std::fs::File>>,
    error: Option<LogError>,
    input: InputMsg,
    tick: u64,
    last_clock: Option<(Time, Option<i64>)>,
}

impl FieldRecorder {
    /// Start the log at `path` for a flight of `scenario`'s stack against `kind`, alight sending
    /// `output` (`attitude`, `landing-target`), started at `started_unix_ns`.
    pub fn create(
        path: &Path,
        scenario: &Scenario,
        kind: AutopilotKind,
        output: &str,
        started_unix_ns: i128,
    ) -> Result<Self, LogError> {
        let mut meta = trial_metadata(scenario, 0, &RecordOptions::default());
        meta.insert("source".into(), "mavlink".into());
        meta.insert("autopilot".into(), kind.name().into());
        meta.insert("output".into(), output.into());
        meta.insert("started_unix_ns".into(), started_unix_ns.to_string());
        let log = LogWriter::create(path, &meta)?;
        Ok(FieldRecorder {
            log,
            error: None,
            input: empty_input(),
            tick: 0,
            last_clock: None,
        })
    }

    fn put<M: serde::Serialize>(&mut self, topic: Topic, t: Time, m: &M) {
        if self.error.is_none() {
            if let Err(e) = self.log.write(topic, t.as_nanos(), m) {
                self.error = Some(e);
            }
        }
    }

    /// One companion period.
    pub fn period(&mut self, io: &CompanionIo, clock: &ClockSync, reboots: u64) {
        let (t, tick) = (io.t, self.tick);
        self.tick += 1;
        let t_ns = t.as_nanos();
        let sensors = UavSensors {
            odometry: io.odometry,
            fixes: io.fixes,
            range_m: io.range_m,
            // The state source's detections are not part of the input (they are the previous
            // period's, which replay takes from the previous input).
            detections: &[],
        };
        fill_input(
            &mut self.input,
            tick,
            t_ns,
            io.state,
            io.detections,
            &sensors,
        );
        if self.error.is_none() {
            if let Err(e) = self.log.write(Topic::Input, t_ns, &self.input) {
                self.error = Some(e);
            }
        }
        if let Some(out) = io.output {
            self.put(Topic::Output, t, &output_msg(tick, t_ns, out));
        }
        let offset = clock.offset_ns();
        let due = self.last_clock.is_none_or(|(at, last)| {
            (t - at).as_secs_f64() >= 1.0
                || match (last, offset) {
                    (Some(a), Some(b)) => (a - b).abs() > 1_000_000,
                    (a, b) => a.is_some() != b.is_some(),
                }
        });
        if due {
            self.last_clock = Some((t, offset));
            let m = ClockMsg {
                t_ns,
                offset_ns: offset,
                round_trip_ns: clock.round_trip_ns(),
                autopilot_boot_ns: clock.to_local(0),
                reboots,
            };
            self.put(Topic::Clock, t, &m);
        }
    }

    /// Close the log; the first write error, if any, is returned.
    pub fn finish(self) -> Result<(), LogError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        self.log.finish().map(|_| ())
    }
}

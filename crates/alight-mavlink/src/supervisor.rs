//! The companion's supervision of a flight: when it may command, when it must stop, and which
//! mode it asks for, as a pure function of time and what the autopilot said.
//!
//! Order of a flight (documented in docs/field.md):
//! 1. **Streaming.** From the first fresh telemetry the companion streams attitude targets
//!    (level, the autopilot's current thrust estimate) at the control rate. PX4 accepts OFFBOARD
//!    only after it has received setpoints for `offboard_warmup_s` (> 1 s, at > 2 Hz).
//! 2. **Requesting.** Then it asks for the companion mode (PX4 OFFBOARD, ArduCopter
//!    GUIDED_NOGPS), repeating every `mode_retry_s` until the heartbeat reports it.
//! 3. **Commanding.** The stack's commands go out while the heartbeat reports the companion
//!    mode and telemetry is fresh.
//! 4. **Ended**, one of:
//!    - *pilot took over*: the heartbeat reports another mode while commanding: stop at once,
//!      request nothing;
//!    - *stale telemetry*: none for `stale_after_s` (0.2 s): request the hold mode (PX4
//!      AUTO.LOITER, ArduCopter BRAKE) and stop streaming;
//!    - *late telemetry*: messages arriving more than `late_after_s` (60 ms) after they were
//!      valid, for `late_for_s` (0.5 s) in a row ([`Supervisor::note_latency`]): the stack's
//!      feedback would act on a past the flight controller has left; the same as stale;
//!    - *landed*: the stack detected its touchdown: request a forced disarm (the autopilots'
//!      land detectors refuse a normal one on a moving roof), if the interlock allows it;
//!    - *operator abort*: request the hold mode and stop.
//!
//!    After stale telemetry or an abort the hold request is repeated every `mode_retry_s`
//!    until a heartbeat reports the hold (a request sent into a dead link is lost).

use crate::profile::FlightMode;
use serde::Serialize;

/// Timing of the supervision.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupervisorConfig {
    /// Telemetry older than this is stale, s.
    pub stale_after_s: f64,
    /// Setpoints streamed before the companion mode is requested, s.
    pub offboard_warmup_s: f64,
    /// A mode request is repeated this often until granted, s.
    pub mode_retry_s: f64,
    /// A forced disarm after touchdown is allowed (the interlock).
    pub allow_forced_disarm: bool,
    /// Telemetry older than this on arrival is late, s.
    pub late_after_s: f64,
    /// … for this long in a row ends the flight, s.
    pub late_for_s: f64,
}

impl Default for SupervisorConfig {
    fn default() -> Self {
        SupervisorConfig {
            stale_after_s: 0.2,
            offboard_warmup_s: 1.2,
            mode_retry_s: 0.5,
            allow_forced_disarm: true,
            late_after_s: 0.06,
            late_for_s: 0.5,
        }
    }
}

/// Where the flight is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// No telemetry yet.
    Waiting,
    /// Streaming setpoints, the companion mode not yet requested.
    Streaming,
    /// Asking for the companion mode.
    Requesting,
    /// Commanding.
    Commanding,
    /// Ended (see [`Ending`]).
    Ended(Ending),
}

/// How a flight ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Ending {
    /// The heartbeat reported another mode while commanding.
    PilotTookOver,
    /// Telemetry stopped.
    StaleTelemetry,
    /// Telemetry kept arriving too late.
    LateTelemetry,
    /// Touchdown detected; disarm requested (or not, without the interlock).
    Landed,
    /// The operator aborted.
    OperatorAbort,
    /// The companion refused to fly (a parameter the bridge depends on is wrong or unanswered).
    Refused,
}

/// What the companion does this period.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Actions {
    /// Send an attitude target now.
    pub stream: bool,
    /// The stack's command (not a placeholder) goes in it.
    pub command: bool,
    /// Request this mode now.
    pub request_mode: Option<FlightMode>,
    /// Request a forced disarm now.
    pub force_disarm: bool,
}

/// The supervisor (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    config: SupervisorConfig,
    stage: Stage,
    streaming_since_s: f64,
    last_request_s: f64,
    late_since_s: Option<f64>,
    late: bool,
}

impl Supervisor {
    /// Before any telemetry.
    pub fn new(config: SupervisorConfig) -> Self {
        Supervisor {
            config,
            stage: Stage::Waiting,
            streaming_since_s: 0.0,
            last_request_s: f64::NEG_INFINITY,
            late_since_s: None,
            late: false,
        }
    }

    /// A telemetry message arrived at `now_s`, `latency_s` after it was valid (the autopilot's
    /// stamp on the stack's clock).
    pub fn note_latency(&mut self, now_s: f64, latency_s: f64) {
        if latency_s > self.config.late_after_s {
            let since = *self.late_since_s.get_or_insert(now_s);
            self.late |= now_s - since >= self.config.late_for_s;
        } else {
            self.late_since_s = None;
        }
    }

    /// The stage.
    pub fn stage(&self) -> Stage {
        self.stage
    }

    /// Refuse to fly (before streaming: nothing is requested).
    pub fn refuse(&mut self) {
        if !matches!(self.stage, Stage::Ended(_)) {
            self.stage = Stage::Ended(Ending::Refused);
        }
    }

    fn end(
        &mut self,
        now_s: f64,
        ending: Ending,
        request: Option<FlightMode>,
        disarm: bool,
    ) -> Actions {
        self.stage = Stage::Ended(ending);
        if request.is_some() {
            self.last_request_s = now_s;
        }
        Actions {
            stream: false,
            command: false,
            request_mode: request,
            force_disarm: disarm,
        }
    }

    /// One period at `now_s`: the age of the newest telemetry, the mode the newest heartbeat
    /// reports, whether the stack detected its touchdown and whether the operator aborted.
    pub fn step(
        &mut self,
        now_s: f64,
        telemetry_age_s: Option<f64>,
        mode: Option<FlightMode>,
        touchdown: bool,
        abort: bool,
    ) -> Actions {
        let idle = Actions {
            stream: false,
            command: false,
            request_mode: None,
            force_disarm: false,
        };
        if let Stage::Ended(e) = self.stage {
            let wants_hold = matches!(
                e,
                Ending::StaleTelemetry | Ending::LateTelemetry | Ending::OperatorAbort
            );
            let due = now_s - self.last_request_s >= self.config.mode_retry_s;
            if wants_hold && due && mode != Some(FlightMode::Hold) {
                self.last_request_s = now_s;
                return Actions {
                    request_mode: Some(FlightMode::Hold),
                    ..idle
                };
            }
            return idle;
        }
        let fresh = telemetry_age_s.is_some_and(|a| a <= self.config.stale_after_s);
        let active = !matches!(self.stage, Stage::Waiting);
        if abort {
            return self.end(now_s, Ending::OperatorAbort, Some(FlightMode::Hold), false);
        }
        if active && !fresh {
            return self.end(now_s, Ending::StaleTelemetry, Some(FlightMode::Hold), false);
        }
        if active && self.late {
            return self.end(now_s, Ending::LateTelemetry, Some(FlightMode::Hold), false);
        }
        if !fresh {
            return idle;
        }
        let stream = Actions {
            stream: true,
            ..idle
        };
        match self.stage {
            Stage::Waiting => {
                self.stage = Stage::Streaming;
                self.streaming_since_s = now_s;
                stream
            }
            Stage::Streaming => {
                if now_s - self.streaming_since_s >= self.config.offboard_warmup_s {
                    self.stage = Stage::Requesting;
                    return self.step(now_s, telemetry_age_s, mode, touchdown, abort);
                }
                stream
            }
            Stage::Requesting => {
                if mode == Some(FlightMode::Companion) {
                    self.stage = Stage::Commanding;
                    return self.step(now_s, telemetry_age_s, mode, touchdown, abort);
                }
                let due = now_s - self.last_request_s >= self.config.mode_retry_s;
                if due {
                    self.last_request_s = now_s;
                }
                Actions {
                    request_mode: due.then_some(FlightMode::Companion),
                    ..stream
                }
            }
            Stage::Commanding => {
                if mode != Some(FlightMode::Companion) {
                    return self.end(now_s, Ending::PilotTookOver, None, false);
                }
                if touchdown {
                    let disarm = self.config.allow_forced_disarm;
                    return self.end(now_s, Ending::Landed, None, disarm);
                }
                Actions {
                    command: true,
                    ..stream
                }
            }
            Stage::Ended(_) => idle,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_until_commanding(s: &mut Supervisor) -> (f64, Vec<(f64, FlightMode)>) {
        let mut requests = Vec::new();
        let mut mode = FlightMode::Other(0);
        for k in 0..500 {
            let t = k as f64 * 0.01;
            let a = s.step(t, Some(0.01), Some(mode), false, false);
            if let Some(m) = a.request_mode {
                requests.push((t, m));
                if requests.len() == 2 {
                    mode = FlightMode::Companion; // granted on the second request
                }
            }
            if a.command {
                return (t, requests);
            }
            assert!(a.stream, "streams from the first fresh telemetry");
        }
        panic!("never commanded");
    }

    #[test]
    fn streams_first_requests_after_the_warmup_and_commands_once_granted() {
        let mut s = Supervisor::new(SupervisorConfig::default());
        assert!(!s.step(0.0, None, None, false, false).stream);
        let (t, requests) = run_until_commanding(&mut s);
        assert!((requests[0].0 - 1.2).abs() < 0.011, "{requests:?}");
        assert!((requests[1].0 - requests[0].0 - 0.5).abs() < 0.011);
        assert!(requests.iter().all(|(_, m)| *m == FlightMode::Companion));
        assert!(t >= requests[1].0);
        assert_eq!(s.stage(), Stage::Commanding);
    }

    #[test]
    fn a_pilot_taking_over_stops_the_commands_at_once_and_asks_for_nothing() {
        let mut s = Supervisor::new(SupervisorConfig::default());
        run_until_commanding(&mut s);
        let a = s.step(
            10.0,
            Some(0.01),
            Some(FlightMode::Other(3 << 16)),
            false,
            false,
        );
        assert_eq!((a.stream, a.command, a.request_mode), (false, false, None));
        assert_eq!(s.stage(), Stage::Ended(Ending::PilotTookOver));
        // Ended is final.
        let later = s.step(11.0, Some(0.01), Some(FlightMode::Companion), false, false);
        assert!(!later.stream && later.request_mode.is_none());
    }

    #[test]
    fn stale_telemetry_asks_for_the_hold_and_stops_streaming() {
        let mut s = Supervisor::new(SupervisorConfig::default());
        run_until_commanding(&mut s);
        let a = s.step(10.0, Some(0.25), Some(FlightMode::Companion), false, false);
        assert_eq!(a.request_mode, Some(FlightMode::Hold));
        assert!(!a.stream);
        assert_eq!(s.stage(), Stage::Ended(Ending::StaleTelemetry));
        // Repeated until the heartbeat says hold (the first may have been lost).
        assert_eq!(
            s.step(10.2, None, Some(FlightMode::Companion), false, false)
                .request_mode,
            None
        );
        assert_eq!(
            s.step(10.5, None, Some(FlightMode::Companion), false, false)
                .request_mode,
            Some(FlightMode::Hold)
        );
        assert_eq!(
            s.step(11.5, None, Some(FlightMode::Hold), false, false)
                .request_mode,
            None
        );
    }

    #[test]
    fn telemetry_late_for_half_a_second_hands_over_to_the_hold() {
        let mut s = Supervisor::new(SupervisorConfig::default());
        run_until_commanding(&mut s);
        for k in 0..40 {
            let t = 10.0 + k as f64 * 0.01;
            // A single late message now and then is not it.
            s.note_latency(t, if k % 10 == 0 { 0.1 } else { 0.01 });
            assert!(
                s.step(t, Some(0.01), Some(FlightMode::Companion), false, false)
                    .command
            );
        }
        for k in 0..60 {
            let t = 11.0 + k as f64 * 0.01;
            s.note_latency(t, 0.1);
            s.step(t, Some(0.01), Some(FlightMode::Companion), false, false);
        }
        assert_eq!(s.stage(), Stage::Ended(Ending::LateTelemetry));
    }

    #[test]
    fn touchdown_forces_a_disarm_only_behind_the_interlock() {
        for allow in [true, false] {
            let mut s = Supervisor::new(SupervisorConfig {
                allow_forced_disarm: allow,
                ..SupervisorConfig::default()
            });
            run_until_commanding(&mut s);
            let a = s.step(10.0, Some(0.01), Some(FlightMode::Companion), true, false);
            assert_eq!(a.force_disarm, allow);
            assert_eq!(s.stage(), Stage::Ended(Ending::Landed));
        }
    }

    #[test]
    fn an_operator_abort_hands_over_to_the_hold() {
        let mut s = Supervisor::new(SupervisorConfig::default());
        run_until_commanding(&mut s);
        let a = s.step(10.0, Some(0.01), Some(FlightMode::Companion), false, true);
        assert_eq!(a.request_mode, Some(FlightMode::Hold));
        assert_eq!(s.stage(), Stage::Ended(Ending::OperatorAbort));
    }
}

//! Write a log, read it back; cut it at every offset; damage it.

use alight_log::messages::{DetectionMsg, InputMsg, UavStateMsg};
use alight_log::num::F;
use alight_log::{FlightLog, LogError, LogWriter, Topic};
use alight_msgs::{PadDetection, Time, UavState, Vec3};
use std::collections::BTreeMap;
use std::io::Cursor;

fn input(tick: u64) -> InputMsg {
    let t = Time::from_millis(10 * tick as i64);
    let x = tick as f64 / 3.0;
    InputMsg {
        tick,
        t_ns: t.as_nanos(),
        uav: UavStateMsg::of(&UavState::at_rest(Vec3::new(x, -x, 1e-17 * x))),
        detections: (0..tick % 3)
            .map(|k| {
                DetectionMsg::of(&PadDetection {
                    t_capture: t,
                    p_w: Vec3::new(x, k as f64, 1.5),
                    pixel: [x, 0.1],
                    ring_diameter_px: 7.0,
                    sigma_m: 0.05,
                    height_above_pad_m: None,
                })
            })
            .collect(),
        range_m: (!tick.is_multiple_of(5)).then_some(F(if tick == 7 { f64::INFINITY } else { x })),
        odometry: Vec::new(),
        fixes: Vec::new(),
    }
}

/// 3.5 s of inputs at 100 Hz.
fn log_bytes() -> Vec<u8> {
    let meta = BTreeMap::from([("seed".to_string(), "7".to_string())]);
    let mut w = LogWriter::new(Cursor::new(Vec::new()), &meta).expect("create");
    for tick in 0..350 {
        w.write(Topic::Input, 10_000_000 * tick as i64, &input(tick))
            .expect("write");
    }
    w.finish().expect("finish").into_inner()
}

#[test]
fn a_log_reads_back_whole_and_exact() {
    let bytes = log_bytes();
    let log = FlightLog::read(&bytes).expect("reads");
    assert!(log.truncated.is_none(), "{:?}", log.truncated);
    assert_eq!(log.meta("seed").ok(), Some("7"));
    let inputs: Vec<InputMsg> = log.decode(Topic::Input).expect("decodes");
    assert_eq!(inputs.len(), 350);
    for (tick, m) in inputs.iter().enumerate() {
        let want = input(tick as u64);
        assert_eq!(m.tick, want.tick);
        assert_eq!(m.detections.len(), want.detections.len());
        let (a, b) = (m.uav.state(), want.uav.state());
        assert_eq!(a.p_w.z.to_bits(), b.p_w.z.to_bits());
        assert_eq!(
            m.range_m.map(|r| r.0.to_bits()),
            want.range_m.map(|r| r.0.to_bits())
        );
    }
    // Chunks of at most 1 s: 3.5 s of messages make at least 4.
    assert!(log.chunks >= 4, "{} chunks", log.chunks);
    let c = log.channel("/alight/input").expect("channel");
    assert_eq!(c.schema_name, "alight.PilotInput");
    assert_eq!(c.messages, 350);
}

#[test]
fn a_log_cut_anywhere_reads_up_to_its_last_complete_chunk() {
    let bytes = log_bytes();
    let whole: Vec<InputMsg> = FlightLog::read(&bytes)
        .expect("reads")
        .decode(Topic::Input)
        .expect("decodes");
    let mut seen_counts = std::collections::BTreeSet::new();
    let stride = bytes.len() / 700 + 1;
    let cuts = (0..64).chain((64..bytes.len()).step_by(stride));
    for cut in cuts {
        match FlightLog::read(&bytes[..cut]) {
            Err(LogError::NotMcap) => assert!(cut < 8, "cut at {cut}: not MCAP"),
            Err(e) => panic!("cut at {cut}: {e}"),
            Ok(log) => {
                let got: Vec<InputMsg> = log.decode(Topic::Input).expect("decodes");
                assert!(got.len() <= whole.len());
                assert_eq!(&got[..], &whole[..got.len()], "cut at {cut}: not a prefix");
                if got.len() < whole.len() {
                    assert!(log.truncated.is_some(), "cut at {cut} not reported");
                }
                seen_counts.insert(got.len());
            }
        }
    }
    // Whole chunks only: a handful of distinct prefix lengths, not one per message.
    assert!(
        seen_counts.len() >= 4 && seen_counts.len() < 20,
        "{seen_counts:?}"
    );
}

#[test]
fn damage_inside_a_chunk_is_an_error_naming_it() {
    let mut bytes = log_bytes();
    let at = bytes
        .windows(6)
        .position(|w| w == b"\"tick\"")
        .expect("a message")
        + 40;
    bytes[at] ^= 0x55;
    match FlightLog::read(&bytes) {
        Err(LogError::Corrupt(m)) => assert!(m.contains("CRC"), "{m}"),
        other => panic!("expected a CRC error, got {other:?}"),
    }
    assert!(matches!(
        FlightLog::read(b"not a log at all"),
        Err(LogError::NotMcap)
    ));
}

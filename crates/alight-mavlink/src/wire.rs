//! MAVLink 2 frames to and from bytes, with the `mavlink` crate's codec (common dialect).
//!
//! A datagram (or a stream's bytes) may hold several frames and any amount of garbage: the
//! decoder skips to each frame start, checks its CRC and keeps the frames that pass; what it
//! skipped and what failed are counted, never an error that stops the link.

use mavlink::dialects::common::MavMessage;
use mavlink::error::MessageReadError;
use mavlink::{MavHeader, MavlinkReader, SigningData};

/// A decoded frame.
pub type Frame = (MavHeader, MavMessage);

/// What one decode saw.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Frames decoded.
    pub frames: u64,
    /// Refusals: frames that did not parse, and inputs with bytes but no valid frame at all
    /// (the codec skips bad CRCs and stray bytes silently while it looks for the next frame).
    pub rejected: u64,
}

/// Frames from one system and component, numbered in sequence (the header each sender keeps).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Outbox {
    ids: (u8, u8),
    sequence: u8,
}

impl Outbox {
    /// Frames from `ids` = (system, component).
    pub fn new(ids: (u8, u8)) -> Self {
        Outbox { ids, sequence: 0 }
    }

    /// Append `msg` to `out` with the next header.
    pub fn push(&mut self, out: &mut Vec<Frame>, msg: MavMessage) {
        let header = MavHeader {
            system_id: self.ids.0,
            component_id: self.ids.1,
            sequence: self.sequence,
        };
        self.sequence = self.sequence.wrapping_add(1);
        out.push((header, msg));
    }
}

/// Append the MAVLink 2 encoding of `msg` to `out`.
pub fn encode(header: MavHeader, msg: &MavMessage, out: &mut Vec<u8>) {
    encode_signed(header, msg, None, out);
}

/// … signed with `signing` (MAVLink 2 message signing) when given.
pub fn encode_signed(
    header: MavHeader,
    msg: &MavMessage,
    signing: Option<&SigningData>,
    out: &mut Vec<u8>,
) {
    // Writing to a Vec cannot fail.
    let _ = mavlink::write_v2_msg_signed(out, header, msg, signing);
}

/// Decode every frame in `bytes` into `out` (appended).
pub fn decode(bytes: &[u8], out: &mut Vec<Frame>) -> DecodeStats {
    decode_signed(bytes, None, out)
}

/// … keeping, with `signing`, only frames whose signature checks (unsigned ones and bad
/// signatures are skipped like bad CRCs).
pub fn decode_signed(
    bytes: &[u8],
    signing: Option<&SigningData>,
    out: &mut Vec<Frame>,
) -> DecodeStats {
    let mut stats = DecodeStats::default();
    let mut reader = MavlinkReader::new(bytes);
    // Each call consumes input; the loop ends at the end of the bytes. The bound guards
    // against a decoder that would not advance.
    for _ in 0..=bytes.len() {
        match reader.read_any_message_signed::<MavMessage>(signing) {
            Ok(frame) => {
                stats.frames += 1;
                out.push(frame);
            }
            Err(MessageReadError::Io(_)) => break,
            Err(MessageReadError::Parse(_)) => stats.rejected += 1,
        }
    }
    if stats.frames == 0 && !bytes.is_empty() {
        stats.rejected += 1;
    }
    stats
}

/// The length of the complete MAVLink frames (and garbage) at the start of a byte stream: what
/// [`decode`] can take now; the rest is a frame still arriving.
pub fn complete_prefix(bytes: &[u8]) -> usize {
    let (mut i, mut end) = (0, 0);
    while i < bytes.len() {
        let total = match bytes[i] {
            0xfd if i + 3 <= bytes.len() => {
                let signed = bytes[i + 2] & 0x01 != 0;
                12 + usize::from(bytes[i + 1]) + if signed { 13 } else { 0 }
            }
            0xfe if i + 2 <= bytes.len() => 8 + usize::from(bytes[i + 1]),
            0xfd | 0xfe => break,
            _ => {
                i += 1;
                end = i;
                continue;
            }
        };
        if i + total > bytes.len() {
            break;
        }
        i += total;
        end = i;
    }
    end
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::{
        MavAutopilot, MavModeFlag, MavState, MavType, HEARTBEAT_DATA, TIMESYNC_DATA,
    };

    fn heartbeat() -> MavMessage {
        MavMessage::HEARTBEAT(HEARTBEAT_DATA {
            custom_mode: 6 << 16,
            mavtype: MavType::MAV_TYPE_QUADROTOR,
            autopilot: MavAutopilot::MAV_AUTOPILOT_PX4,
            base_mode: MavModeFlag::MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
            system_status: MavState::MAV_STATE_ACTIVE,
            mavlink_version: 3,
        })
    }

    fn header(seq: u8) -> MavHeader {
        MavHeader {
            system_id: 1,
            component_id: 1,
            sequence: seq,
        }
    }

    #[test]
    fn frames_round_trip_several_to_a_datagram() {
        let mut bytes = Vec::new();
        encode(header(0), &heartbeat(), &mut bytes);
        let sync = MavMessage::TIMESYNC(TIMESYNC_DATA {
            tc1: 0,
            ts1: 42,
            ..Default::default()
        });
        encode(header(1), &sync, &mut bytes);
        let mut out = Vec::new();
        let stats = decode(&bytes, &mut out);
        assert_eq!(
            stats,
            DecodeStats {
                frames: 2,
                rejected: 0
            }
        );
        assert_eq!(out[0].1, heartbeat());
        assert_eq!(out[1].1, sync);
        assert_eq!(out[1].0.sequence, 1);
    }

    #[test]
    fn garbage_around_and_inside_frames_is_skipped_and_counted() {
        let mut bytes = vec![0xfd, 0x00, 0x13, 0x37, 0xfe, 0x02];
        encode(header(7), &heartbeat(), &mut bytes);
        let mut broken = Vec::new();
        encode(header(8), &heartbeat(), &mut broken);
        let n = broken.len();
        broken[n - 1] ^= 0xff; // a bad CRC
        bytes.extend_from_slice(&broken);
        bytes.extend_from_slice(&[0xfd; 9]);
        encode(header(9), &heartbeat(), &mut bytes);
        let mut out = Vec::new();
        decode(&bytes, &mut out);
        let seqs: Vec<u8> = out.iter().map(|(h, _)| h.sequence).collect();
        assert_eq!(seqs, [7, 9]);
        // A datagram of nothing but a broken frame is one refusal.
        let stats = decode(&broken, &mut Vec::new());
        assert_eq!(
            stats,
            DecodeStats {
                frames: 0,
                rejected: 1
            }
        );
    }

    #[test]
    fn a_stream_is_cut_after_its_last_complete_frame() {
        let mut bytes = vec![0x13, 0x37];
        encode(header(1), &heartbeat(), &mut bytes);
        let one = bytes.len();
        encode(header(2), &heartbeat(), &mut bytes);
        assert_eq!(complete_prefix(&bytes), bytes.len());
        for cut in one..bytes.len() {
            assert_eq!(complete_prefix(&bytes[..cut]), one, "cut at {cut}");
        }
        let mut out = Vec::new();
        decode(&bytes[..one], &mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn signed_frames_pass_only_with_the_key() {
        use mavlink::{SigningConfig, SigningData};
        let key = SigningData::from_config(SigningConfig::new([7; 32], 0, true, false));
        let other = SigningData::from_config(SigningConfig::new([8; 32], 0, true, false));
        let mut bytes = Vec::new();
        encode_signed(header(1), &heartbeat(), Some(&key), &mut bytes);
        assert_eq!(
            complete_prefix(&bytes),
            bytes.len(),
            "the signature is counted"
        );
        let mut out = Vec::new();
        decode_signed(&bytes, Some(&other), &mut out);
        assert!(out.is_empty(), "a wrong key");
        let mut unsigned = Vec::new();
        encode(header(2), &heartbeat(), &mut unsigned);
        decode_signed(&unsigned, Some(&key), &mut out);
        assert!(out.is_empty(), "unsigned, not allowed");
        decode_signed(&bytes, Some(&key), &mut out);
        assert_eq!(out.len(), 1);
    }

    #[test]
    fn random_bytes_never_panic() {
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut out = Vec::new();
        for len in [0usize, 1, 7, 280, 2048] {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    x ^= x << 13;
                    x ^= x >> 7;
                    x ^= x << 17;
                    x as u8
                })
                .collect();
            decode(&bytes, &mut out);
        }
    }
}

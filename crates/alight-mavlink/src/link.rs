//! A MAVLink link that never blocks: the `--connect` grammar, a non-blocking UDP socket, and the
//! counters a supervisor reads.
//!
//! Addresses: `udpin:HOST:PORT` (bind, answer whoever spoke last), `udpout:HOST:PORT` (send
//! there, from an ephemeral port). `tcpout:` and `serial:` are parsed and refused with a clear
//! error until their transports land (docs/field.md).

use crate::wire::{decode, encode, DecodeStats, Frame};
use mavlink::dialects::common::MavMessage;
use mavlink::MavHeader;
use std::io;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::str::FromStr;

/// Where to connect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Address {
    /// Bind here; the peer is whoever sent last.
    UdpIn(SocketAddr),
    /// Send here.
    UdpOut(SocketAddr),
}

/// A `--connect` address that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum AddressError {
    /// Not `scheme:rest`, or an unknown scheme.
    #[error(
        "`{0}`: expected udpin:HOST:PORT, udpout:HOST:PORT, tcpout:HOST:PORT or serial:DEVICE:BAUD"
    )]
    Grammar(String),
    /// The host and port do not resolve.
    #[error("`{0}`: {1}")]
    Resolve(String, String),
    /// A transport this build does not have yet.
    #[error("`{0}`: the {1} transport is not built yet (use udpin: or udpout:)")]
    Unsupported(String, &'static str),
}

impl FromStr for Address {
    type Err = AddressError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (scheme, rest) = s
            .split_once(':')
            .ok_or_else(|| AddressError::Grammar(s.to_string()))?;
        let resolve = |rest: &str| -> Result<SocketAddr, AddressError> {
            rest.to_socket_addrs()
                .map_err(|e| AddressError::Resolve(s.to_string(), e.to_string()))?
                .next()
                .ok_or_else(|| AddressError::Resolve(s.to_string(), "no address".into()))
        };
        match scheme {
            "udpin" => Ok(Address::UdpIn(resolve(rest)?)),
            "udpout" => Ok(Address::UdpOut(resolve(rest)?)),
            "tcpout" | "tcpin" => Err(AddressError::Unsupported(s.to_string(), "TCP")),
            "serial" => Err(AddressError::Unsupported(s.to_string(), "serial")),
            _ => Err(AddressError::Grammar(s.to_string())),
        }
    }
}

/// What went over the link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Datagrams received.
    pub datagrams: u64,
    /// Frames decoded.
    pub frames: u64,
    /// Frames or garbage refused by the decoder.
    pub rejected: u64,
    /// Frames sent.
    pub sent: u64,
    /// Sends that failed (nobody to send to yet, or the socket refused).
    pub send_failures: u64,
}

/// A non-blocking UDP MAVLink link.
pub struct Link {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    fixed_peer: bool,
    buffer: Vec<u8>,
    out: Vec<u8>,
    stats: LinkStats,
    header: MavHeader,
}

impl Link {
    /// Open `address`, speaking as `system_id`/`component_id`.
    pub fn open(address: Address, system_id: u8, component_id: u8) -> io::Result<Self> {
        let (socket, peer, fixed_peer) = match address {
            Address::UdpIn(a) => (UdpSocket::bind(a)?, None, false),
            Address::UdpOut(a) => {
                let any: SocketAddr = if a.is_ipv4() {
                    "0.0.0.0:0".parse().map_err(io::Error::other)?
                } else {
                    "[::]:0".parse().map_err(io::Error::other)?
                };
                (UdpSocket::bind(any)?, Some(a), true)
            }
        };
        socket.set_nonblocking(true)?;
        Ok(Link {
            socket,
            peer,
            fixed_peer,
            buffer: vec![0; 65_536],
            out: Vec::with_capacity(512),
            stats: LinkStats::default(),
            header: MavHeader {
                system_id,
                component_id,
                sequence: 0,
            },
        })
    }

    /// The local address (for tests binding port 0).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// The counters.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    /// Every frame that has arrived, appended to `frames`; returns at once.
    pub fn poll(&mut self, frames: &mut Vec<Frame>) {
        loop {
            match self.socket.recv_from(&mut self.buffer) {
                Ok((n, from)) => {
                    self.stats.datagrams += 1;
                    if !self.fixed_peer {
                        self.peer = Some(from);
                    }
                    let DecodeStats {
                        frames: f,
                        rejected,
                    } = decode(&self.buffer[..n], frames);
                    self.stats.frames += f;
                    self.stats.rejected += rejected;
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                // ICMP port unreachable from a previous send and the like: not fatal.
                Err(_) => break,
            }
        }
    }

    /// Send `msg` to the peer (counted as a failure when there is none yet).
    pub fn send(&mut self, msg: &MavMessage) {
        let Some(peer) = self.peer else {
            self.stats.send_failures += 1;
            return;
        };
        self.out.clear();
        encode(self.header, msg, &mut self.out);
        self.header.sequence = self.header.sequence.wrapping_add(1);
        match self.socket.send_to(&self.out, peer) {
            Ok(_) => self.stats.sent += 1,
            Err(_) => self.stats.send_failures += 1,
        }
    }

    /// Send raw bytes to the peer (fault injection in tests: garbage on the link).
    pub fn send_raw(&mut self, bytes: &[u8]) {
        if let Some(peer) = self.peer {
            let _ = self.socket.send_to(bytes, peer);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mavlink::dialects::common::TIMESYNC_DATA;

    #[test]
    fn the_connect_grammar_names_what_is_wrong() {
        assert!(matches!(
            "udpin:127.0.0.1:14540".parse::<Address>(),
            Ok(Address::UdpIn(_))
        ));
        assert!(matches!(
            "udpout:127.0.0.1:14540".parse::<Address>(),
            Ok(Address::UdpOut(_))
        ));
        let e = "serial:/dev/ttyACM0:921600".parse::<Address>().unwrap_err();
        assert!(e.to_string().contains("serial"), "{e}");
        let e = "carrier-pigeon".parse::<Address>().unwrap_err();
        assert!(e.to_string().contains("expected udpin"), "{e}");
        assert!("udpin:nonsense".parse::<Address>().is_err());
    }

    #[test]
    fn udp_in_answers_whoever_spoke_and_never_blocks() {
        let any: Address = "udpin:127.0.0.1:0".parse().unwrap();
        let mut server = Link::open(any, 1, 1).unwrap();
        let port = server.local_addr().unwrap().port();
        let to: Address = format!("udpout:127.0.0.1:{port}").parse().unwrap();
        let mut client = Link::open(to, 255, 191).unwrap();
        let mut frames = Vec::new();
        server.poll(&mut frames); // nothing yet: returns at once
        assert!(frames.is_empty());
        server.send(&MavMessage::TIMESYNC(TIMESYNC_DATA::default()));
        assert_eq!(server.stats().send_failures, 1, "no peer yet");
        client.send(&MavMessage::TIMESYNC(TIMESYNC_DATA {
            tc1: 0,
            ts1: 5,
            ..Default::default()
        }));
        client.send_raw(&[0xfd, 1, 2, 3]);
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(2);
        while frames.is_empty() && std::time::Instant::now() < deadline {
            server.poll(&mut frames);
        }
        assert_eq!(frames.len(), 1);
        assert_eq!(frames[0].0.system_id, 255);
        // Now the server knows its peer.
        server.send(&MavMessage::TIMESYNC(TIMESYNC_DATA {
            tc1: 9,
            ts1: 5,
            ..Default::default()
        }));
        let mut back = Vec::new();
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(2);
        while back.is_empty() && std::time::Instant::now() < deadline {
            client.poll(&mut back);
        }
        assert!(matches!(
            back[0].1,
            MavMessage::TIMESYNC(TIMESYNC_DATA { tc1: 9, .. })
        ));
    }
}

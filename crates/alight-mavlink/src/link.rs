//! A MAVLink link that never blocks: the `--connect` grammar, the transports, and the
//! counters a supervisor reads.
//!
//! Addresses: `udpin:HOST:PORT` (bind, answer whoever spoke last), `udpout:HOST:PORT` (send
//! there, from an ephemeral port), `tcpout:HOST:PORT` (connect there at open; a lost connection
//! is counted and not retried: the supervision sees stale telemetry), `tcpin:HOST:PORT` (listen,
//! take one peer at a time, the next when it leaves), `serial:DEVICE:BAUD` (with the `serial`
//! cargo feature; refused with a message naming the feature without it). Streams are cut after
//! their last complete frame, the rest kept for the next read (at most 64 KiB: a peer sending
//! more without a frame is garbage, dropped and counted).
//!
//! With a signing key (MAVLink 2 message signing, 32 bytes) every frame sent is signed and only
//! frames signed with the same key are accepted.

use crate::wire::{complete_prefix, decode_signed, encode_signed, DecodeStats, Frame};
use mavlink::dialects::common::MavMessage;
use mavlink::{MavHeader, SigningConfig, SigningData};
use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs, UdpSocket};
use std::str::FromStr;
use std::time::Duration;

/// Where to connect.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Address {
    /// Bind here; the peer is whoever sent last.
    UdpIn(SocketAddr),
    /// Send here.
    UdpOut(SocketAddr),
    /// Connect here over TCP.
    TcpOut(SocketAddr),
    /// Listen here for one TCP peer.
    TcpIn(SocketAddr),
    /// A serial device at a baud rate.
    Serial {
        /// The device, e.g. `/dev/ttyACM0`.
        device: String,
        /// Bits per second.
        baud: u32,
    },
}

/// A `--connect` address that cannot be used.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum AddressError {
    /// Not `scheme:rest`, or an unknown scheme.
    #[error(
        "`{0}`: expected udpin:HOST:PORT, udpout:HOST:PORT, tcpout:HOST:PORT, tcpin:HOST:PORT or serial:DEVICE:BAUD"
    )]
    Grammar(String),
    /// The host and port do not resolve.
    #[error("`{0}`: {1}")]
    Resolve(String, String),
    /// A serial address without a usable baud rate.
    #[error("`{0}`: the baud rate must be a positive whole number (serial:DEVICE:BAUD)")]
    Baud(String),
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
            "tcpout" => Ok(Address::TcpOut(resolve(rest)?)),
            "tcpin" => Ok(Address::TcpIn(resolve(rest)?)),
            "serial" => {
                let (device, baud) = rest
                    .rsplit_once(':')
                    .ok_or_else(|| AddressError::Baud(s.to_string()))?;
                let baud: u32 = baud
                    .parse()
                    .ok()
                    .filter(|b| *b > 0)
                    .ok_or_else(|| AddressError::Baud(s.to_string()))?;
                if device.is_empty() {
                    return Err(AddressError::Grammar(s.to_string()));
                }
                Ok(Address::Serial {
                    device: device.to_string(),
                    baud,
                })
            }
            _ => Err(AddressError::Grammar(s.to_string())),
        }
    }
}

/// A `--signing-key`: 32 bytes as 64 hexadecimal characters.
pub fn parse_signing_key(hex: &str) -> Result<[u8; 32], String> {
    let hex = hex.trim();
    if hex.len() != 64 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(format!(
            "a signing key is 32 bytes as 64 hexadecimal characters; got {} characters",
            hex.len()
        ));
    }
    let mut key = [0u8; 32];
    for (i, byte) in key.iter_mut().enumerate() {
        *byte = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).map_err(|e| e.to_string())?;
    }
    Ok(key)
}

/// What went over the link.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct LinkStats {
    /// Datagrams (or stream reads) received.
    pub datagrams: u64,
    /// Frames decoded.
    pub frames: u64,
    /// Frames or garbage refused by the decoder.
    pub rejected: u64,
    /// Frames sent.
    pub sent: u64,
    /// Sends that failed (nobody to send to yet, or the transport refused).
    pub send_failures: u64,
    /// Stream connections lost.
    pub disconnects: u64,
}

/// The largest partial frame kept between reads of a stream.
const STREAM_KEEP: usize = 65_536;

enum Transport {
    Udp {
        socket: UdpSocket,
        peer: Option<SocketAddr>,
        fixed_peer: bool,
    },
    TcpOut(Option<TcpStream>),
    TcpIn {
        listener: TcpListener,
        peer: Option<TcpStream>,
    },
    #[cfg(feature = "serial")]
    Serial(Box<dyn serialport::SerialPort>),
}

/// A non-blocking MAVLink link.
pub struct Link {
    transport: Transport,
    buffer: Vec<u8>,
    pending: Vec<u8>,
    out: Vec<u8>,
    stats: LinkStats,
    header: MavHeader,
    signing: Option<SigningData>,
}

impl Link {
    /// Open `address`, speaking as `system_id`/`component_id`.
    pub fn open(address: Address, system_id: u8, component_id: u8) -> io::Result<Self> {
        let transport = match address {
            Address::UdpIn(a) => Transport::Udp {
                socket: nonblocking_udp(UdpSocket::bind(a)?)?,
                peer: None,
                fixed_peer: false,
            },
            Address::UdpOut(a) => {
                let any: SocketAddr = if a.is_ipv4() {
                    "0.0.0.0:0".parse().map_err(io::Error::other)?
                } else {
                    "[::]:0".parse().map_err(io::Error::other)?
                };
                Transport::Udp {
                    socket: nonblocking_udp(UdpSocket::bind(any)?)?,
                    peer: Some(a),
                    fixed_peer: true,
                }
            }
            Address::TcpOut(a) => {
                // At open only (start-up): the loop itself never blocks.
                let stream = TcpStream::connect_timeout(&a, Duration::from_secs(3))?;
                stream.set_nonblocking(true)?;
                stream.set_nodelay(true)?;
                Transport::TcpOut(Some(stream))
            }
            Address::TcpIn(a) => {
                let listener = TcpListener::bind(a)?;
                listener.set_nonblocking(true)?;
                Transport::TcpIn {
                    listener,
                    peer: None,
                }
            }
            Address::Serial { device, baud } => open_serial(&device, baud)?,
        };
        Ok(Link {
            transport,
            buffer: vec![0; 65_536],
            pending: Vec::with_capacity(STREAM_KEEP),
            out: Vec::with_capacity(512),
            stats: LinkStats::default(),
            header: MavHeader {
                system_id,
                component_id,
                sequence: 0,
            },
            signing: None,
        })
    }

    /// Sign every frame sent with `key` and accept only frames signed with it.
    pub fn with_signing(mut self, key: [u8; 32]) -> Self {
        self.signing = Some(SigningData::from_config(SigningConfig::new(
            key, 0, true, false,
        )));
        self
    }

    /// The local address (for tests binding port 0; `None` for a serial device).
    pub fn local_addr(&self) -> Option<SocketAddr> {
        match &self.transport {
            Transport::Udp { socket, .. } => socket.local_addr().ok(),
            Transport::TcpOut(s) => s.as_ref().and_then(|s| s.local_addr().ok()),
            Transport::TcpIn { listener, .. } => listener.local_addr().ok(),
            #[cfg(feature = "serial")]
            Transport::Serial(_) => None,
        }
    }

    /// The counters.
    pub fn stats(&self) -> LinkStats {
        self.stats
    }

    fn take(&mut self, n: usize, frames: &mut Vec<Frame>, stream: bool) {
        self.stats.datagrams += 1;
        let bytes: &[u8] = if stream {
            self.pending.extend_from_slice(&self.buffer[..n]);
            let end = complete_prefix(&self.pending);
            &self.pending[..end]
        } else {
            &self.buffer[..n]
        };
        let used = bytes.len();
        if used > 0 {
            let DecodeStats {
                frames: f,
                rejected,
            } = decode_signed(bytes, self.signing.as_ref(), frames);
            self.stats.frames += f;
            self.stats.rejected += rejected;
        }
        if stream {
            self.pending.drain(..used);
            if self.pending.len() >= STREAM_KEEP {
                self.pending.clear();
                self.stats.rejected += 1;
            }
        }
    }

    /// Every frame that has arrived, appended to `frames`; returns at once.
    pub fn poll(&mut self, frames: &mut Vec<Frame>) {
        loop {
            let read = match &mut self.transport {
                Transport::Udp {
                    socket,
                    peer,
                    fixed_peer,
                } => match socket.recv_from(&mut self.buffer) {
                    Ok((n, from)) => {
                        if !*fixed_peer {
                            *peer = Some(from);
                        }
                        Ok((n, false))
                    }
                    Err(e) => Err(e),
                },
                Transport::TcpOut(stream) => read_stream(stream, &mut self.buffer),
                Transport::TcpIn { listener, peer } => {
                    if peer.is_none() {
                        if let Ok((s, _)) = listener.accept() {
                            if s.set_nonblocking(true).is_ok() {
                                let _ = s.set_nodelay(true);
                                self.pending.clear();
                                *peer = Some(s);
                            }
                        }
                    }
                    read_stream(peer, &mut self.buffer)
                }
                #[cfg(feature = "serial")]
                Transport::Serial(port) => match port.read(&mut self.buffer) {
                    Ok(0) => Err(io::ErrorKind::WouldBlock.into()),
                    Ok(n) => Ok((n, true)),
                    Err(e) if e.kind() == io::ErrorKind::TimedOut => {
                        Err(io::ErrorKind::WouldBlock.into())
                    }
                    Err(e) => Err(e),
                },
            };
            match read {
                Ok((n, stream)) => self.take(n, frames, stream),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) if e.kind() == io::ErrorKind::ConnectionAborted => {
                    self.stats.disconnects += 1;
                    break;
                }
                // ICMP port unreachable from a previous send and the like: not fatal.
                Err(_) => break,
            }
        }
    }

    /// Send `msg` to the peer (counted as a failure when there is none yet).
    pub fn send(&mut self, msg: &MavMessage) {
        self.out.clear();
        encode_signed(self.header, msg, self.signing.as_ref(), &mut self.out);
        self.header.sequence = self.header.sequence.wrapping_add(1);
        let sent = write_all(&mut self.transport, &self.out);
        if sent {
            self.stats.sent += 1;
        } else {
            self.stats.send_failures += 1;
        }
    }

    /// Send raw bytes to the peer (fault injection in tests: garbage on the link).
    pub fn send_raw(&mut self, bytes: &[u8]) {
        write_all(&mut self.transport, bytes);
    }
}

fn nonblocking_udp(socket: UdpSocket) -> io::Result<UdpSocket> {
    socket.set_nonblocking(true)?;
    Ok(socket)
}

/// Read a stream; a closed one is dropped (`ConnectionAborted` once).
fn read_stream(stream: &mut Option<TcpStream>, buffer: &mut [u8]) -> io::Result<(usize, bool)> {
    let Some(s) = stream else {
        return Err(io::ErrorKind::WouldBlock.into());
    };
    match s.read(buffer) {
        Ok(0) => {
            *stream = None;
            Err(io::ErrorKind::ConnectionAborted.into())
        }
        Ok(n) => Ok((n, true)),
        Err(e)
            if e.kind() == io::ErrorKind::WouldBlock || e.kind() == io::ErrorKind::Interrupted =>
        {
            Err(e)
        }
        Err(_) => {
            *stream = None;
            Err(io::ErrorKind::ConnectionAborted.into())
        }
    }
}

/// Write a frame whole or not at all (a full socket buffer drops it: never block).
fn write_all(transport: &mut Transport, bytes: &[u8]) -> bool {
    match transport {
        Transport::Udp { socket, peer, .. } => {
            peer.is_some_and(|p| socket.send_to(bytes, p).is_ok())
        }
        Transport::TcpOut(stream) | Transport::TcpIn { peer: stream, .. } => {
            let Some(s) = stream else {
                return false;
            };
            match s.write(bytes) {
                Ok(n) if n == bytes.len() => true,
                // A partial write would leave half a frame: the stream is no longer framed.
                Ok(_) => {
                    *stream = None;
                    false
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => false,
                Err(_) => {
                    *stream = None;
                    false
                }
            }
        }
        #[cfg(feature = "serial")]
        Transport::Serial(port) => port.write_all(bytes).is_ok(),
    }
}

#[cfg(feature = "serial")]
fn open_serial(device: &str, baud: u32) -> io::Result<Transport> {
    let port = serialport::new(device, baud)
        .timeout(Duration::from_millis(0))
        .open()
        .map_err(|e| io::Error::other(format!("{device}: {e}")))?;
    Ok(Transport::Serial(port))
}

#[cfg(not(feature = "serial"))]
fn open_serial(device: &str, _baud: u32) -> io::Result<Transport> {
    Err(io::Error::new(
        io::ErrorKind::Unsupported,
        format!(
            "{device}: this build has no serial transport (build with `--features serial`, or bridge the port to UDP with mavlink-router)"
        ),
    ))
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
        assert_eq!(
            "serial:/dev/ttyACM0:921600".parse::<Address>(),
            Ok(Address::Serial {
                device: "/dev/ttyACM0".into(),
                baud: 921_600
            })
        );
        let e = "serial:/dev/ttyACM0:fast".parse::<Address>().unwrap_err();
        assert!(e.to_string().contains("baud"), "{e}");
        assert!(matches!(
            "tcpout:127.0.0.1:5760".parse::<Address>(),
            Ok(Address::TcpOut(_))
        ));
        assert_eq!(parse_signing_key(&"ab".repeat(32)).unwrap(), [0xab; 32]);
        assert!(parse_signing_key("abcd")
            .unwrap_err()
            .contains("64 hexadecimal"));
        assert!(parse_signing_key(&"zz".repeat(32)).is_err());
        let e = "carrier-pigeon".parse::<Address>().unwrap_err();
        assert!(e.to_string().contains("expected udpin"), "{e}");
        assert!("udpin:nonsense".parse::<Address>().is_err());
    }

    fn poll_until(link: &mut Link, frames: &mut Vec<Frame>, n: usize) {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(2);
        while frames.len() < n && std::time::Instant::now() < deadline {
            link.poll(frames);
        }
    }

    #[test]
    fn tcp_carries_frames_split_across_reads_and_notices_a_lost_peer() {
        let mut server = Link::open("tcpin:127.0.0.1:0".parse().unwrap(), 1, 1).unwrap();
        let port = server.local_addr().unwrap().port();
        let mut client =
            Link::open(format!("tcpout:127.0.0.1:{port}").parse().unwrap(), 1, 191).unwrap();
        let mut frames = Vec::new();
        server.poll(&mut frames); // accepts
                                  // One frame in two pieces with garbage before it, then a whole one.
        let mut bytes = vec![0x13, 0x37];
        crate::wire::encode(
            MavHeader::default(),
            &MavMessage::TIMESYNC(TIMESYNC_DATA {
                ts1: 11,
                ..Default::default()
            }),
            &mut bytes,
        );
        let (a, b) = bytes.split_at(7);
        client.send_raw(a);
        std::thread::sleep(std::time::Duration::from_millis(20));
        server.poll(&mut frames);
        assert!(frames.is_empty(), "half a frame waits");
        client.send_raw(b);
        client.send(&MavMessage::TIMESYNC(TIMESYNC_DATA {
            ts1: 12,
            ..Default::default()
        }));
        poll_until(&mut server, &mut frames, 2);
        assert_eq!(frames.len(), 2, "{frames:?}");
        assert!(matches!(
            frames[0].1,
            MavMessage::TIMESYNC(TIMESYNC_DATA { ts1: 11, .. })
        ));
        // And back.
        server.send(&MavMessage::TIMESYNC(TIMESYNC_DATA {
            tc1: 3,
            ts1: 12,
            ..Default::default()
        }));
        let mut back = Vec::new();
        poll_until(&mut client, &mut back, 1);
        assert_eq!(back.len(), 1);
        drop(client);
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(2);
        while server.stats().disconnects == 0 && std::time::Instant::now() < deadline {
            server.poll(&mut frames);
        }
        assert_eq!(server.stats().disconnects, 1);
    }

    #[test]
    fn a_signed_link_accepts_only_its_key() {
        let key = [0x5a; 32];
        let mut server = Link::open("udpin:127.0.0.1:0".parse().unwrap(), 1, 1)
            .unwrap()
            .with_signing(key);
        let port = server.local_addr().unwrap().port();
        let to: Address = format!("udpout:127.0.0.1:{port}").parse().unwrap();
        let mut good = Link::open(to.clone(), 1, 191).unwrap().with_signing(key);
        let mut bad = Link::open(to.clone(), 1, 192)
            .unwrap()
            .with_signing([1; 32]);
        let mut plain = Link::open(to, 1, 193).unwrap();
        let msg = MavMessage::TIMESYNC(TIMESYNC_DATA::default());
        bad.send(&msg);
        plain.send(&msg);
        good.send(&msg);
        let mut frames = Vec::new();
        poll_until(&mut server, &mut frames, 1);
        std::thread::sleep(std::time::Duration::from_millis(50));
        server.poll(&mut frames);
        let from: Vec<u8> = frames.iter().map(|(h, _)| h.component_id).collect();
        assert_eq!(from, [191], "only the signed frame with the key");
        assert!(server.stats().rejected >= 2, "{:?}", server.stats());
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

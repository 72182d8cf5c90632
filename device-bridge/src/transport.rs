//! Byte transports that carry one protocol frame per message: UDP datagrams, a serial line
//! with SLIP framing, and an in-memory pair for tests.
//!
//! A transport moves opaque frames; validation is the job of
//! [`crate::protocol::FrameReceiver`]. `recv_into` waits at most `timeout` and returns
//! `Ok(None)` when nothing arrived, so a real-time loop can poll it against its deadline.

use std::collections::VecDeque;
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use crate::error::{BridgeError, Result};
use crate::protocol::{SlipDecoder, SlipEncoder, MAX_FRAME_LEN};

/// A frame-oriented, non-blocking-with-timeout transport.
pub trait Transport: Send {
    /// Send one frame. Sending before the peer is known (a listening UDP rig) silently drops.
    fn send(&mut self, frame: &[u8]) -> Result<()>;
    /// Receive one frame into `buf` (at least [`MAX_FRAME_LEN`] long), waiting at most
    /// `timeout`; returns its length, or `None` on timeout. Oversized frames are truncated
    /// to `buf` and will then fail validation.
    fn recv_into(&mut self, buf: &mut [u8], timeout: Duration) -> Result<Option<usize>>;
}

/// UDP transport. The host side [`UdpTransport::connect`]s to the rig; the rig side
/// [`UdpTransport::bind`]s and replies to whoever sent the last *valid* command
/// ([`UdpTransport::adopt_last_source`]).
#[derive(Debug)]
pub struct UdpTransport {
    socket: UdpSocket,
    peer: Option<SocketAddr>,
    last_source: Option<SocketAddr>,
    nonblocking: bool,
}

fn resolve(addr: &str) -> Result<SocketAddr> {
    addr.to_socket_addrs()
        .map_err(|_| BridgeError::Address(addr.to_owned()))?
        .next()
        .ok_or_else(|| BridgeError::Address(addr.to_owned()))
}

impl UdpTransport {
    /// Listen on `addr` ("127.0.0.1:0" picks an ephemeral port); no peer yet.
    pub fn bind(addr: &str) -> Result<Self> {
        let socket = UdpSocket::bind(resolve(addr)?)?;
        Ok(Self {
            socket,
            peer: None,
            last_source: None,
            nonblocking: false,
        })
    }

    /// Bind an ephemeral local port on the same family as `peer` and send to `peer`.
    pub fn connect(peer: &str) -> Result<Self> {
        let peer = resolve(peer)?;
        let local = if peer.is_ipv4() {
            "0.0.0.0:0"
        } else {
            "[::]:0"
        };
        let socket = UdpSocket::bind(local)?;
        socket.connect(peer)?;
        Ok(Self {
            socket,
            peer: Some(peer),
            last_source: None,
            nonblocking: false,
        })
    }

    /// Local address (to learn the ephemeral port).
    pub fn local_addr(&self) -> Result<SocketAddr> {
        Ok(self.socket.local_addr()?)
    }

    /// Source of the last datagram received.
    pub fn last_source(&self) -> Option<SocketAddr> {
        self.last_source
    }

    /// Reply to the source of the last datagram from now on (call after it validated).
    pub fn adopt_last_source(&mut self) {
        if self.last_source.is_some() {
            self.peer = self.last_source;
        }
    }

    /// The current peer.
    pub fn peer(&self) -> Option<SocketAddr> {
        self.peer
    }
}

impl Transport for UdpTransport {
    fn send(&mut self, frame: &[u8]) -> Result<()> {
        let Some(peer) = self.peer else { return Ok(()) };
        let r = if self.socket.peer_addr().is_ok() {
            self.socket.send(frame)
        } else {
            self.socket.send_to(frame, peer)
        };
        match r {
            Ok(_) => Ok(()),
            // A host not (yet) listening: the datagram is lost, like any other.
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::ConnectionRefused | ErrorKind::WouldBlock
                ) =>
            {
                Ok(())
            }
            Err(e) => Err(e.into()),
        }
    }

    fn recv_into(&mut self, buf: &mut [u8], timeout: Duration) -> Result<Option<usize>> {
        // SO_RCVTIMEO is rounded up to the kernel tick (4–10 ms), far too coarse for a 1 kHz
        // loop: poll the non-blocking socket and sleep in short high-resolution slices instead.
        if !self.nonblocking {
            self.socket.set_nonblocking(true)?;
            self.nonblocking = true;
        }
        let deadline = Instant::now() + timeout;
        loop {
            match self.socket.recv_from(buf) {
                Ok((n, from)) => {
                    self.last_source = Some(from);
                    return Ok(Some(n));
                }
                Err(e) if e.kind() == ErrorKind::WouldBlock => {}
                // ICMP port unreachable from an earlier send: not a receive error.
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::ConnectionRefused | ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(e.into()),
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            std::thread::sleep((deadline - now).min(POLL_SLICE));
        }
    }
}

/// Sleep slice of the UDP receive poll loop.
const POLL_SLICE: Duration = Duration::from_micros(100);

/// Serial-line transport: SLIP (RFC 1055) framing over a raw byte stream.
///
/// SLIP was chosen over COBS because it needs no look-ahead (a firmware can transmit while it
/// encodes) and resynchronises on the next 0xC0 after line noise; the worst-case overhead
/// (2×) does not matter at 76-byte frames.
pub struct SerialTransport {
    port: Box<dyn serialport::SerialPort>,
    decoder: SlipDecoder,
    pending: VecDeque<Vec<u8>>,
}

impl std::fmt::Debug for SerialTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SerialTransport")
            .field("port", &self.port.name())
            .finish_non_exhaustive()
    }
}

impl SerialTransport {
    /// Open `path` (e.g. /dev/ttyACM0) at `baud`, 8N1, no flow control.
    pub fn open(path: &str, baud: u32) -> Result<Self> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(1))
            .open()?;
        Ok(Self::from_port(port))
    }

    /// Wrap an already opened port (e.g. one end of a pseudo-terminal pair in tests).
    pub fn from_port(port: Box<dyn serialport::SerialPort>) -> Self {
        Self {
            port,
            decoder: SlipDecoder::new(),
            pending: VecDeque::new(),
        }
    }

    /// Frames dropped by the SLIP layer (overflow, bad escape).
    pub fn slip_discarded(&self) -> u64 {
        self.decoder.discarded
    }
}

impl Transport for SerialTransport {
    fn send(&mut self, frame: &[u8]) -> Result<()> {
        self.port.write_all(&SlipEncoder::encode(frame))?;
        Ok(())
    }

    fn recv_into(&mut self, buf: &mut [u8], timeout: Duration) -> Result<Option<usize>> {
        let deadline = Instant::now() + timeout;
        let mut chunk = [0u8; 512];
        loop {
            if let Some(f) = self.pending.pop_front() {
                let n = f.len().min(buf.len());
                buf[..n].copy_from_slice(&f[..n]);
                return Ok(Some(n));
            }
            let left = deadline.saturating_duration_since(Instant::now());
            self.port
                .set_timeout(left.max(Duration::from_micros(100)))?;
            match self.port.read(&mut chunk) {
                Ok(0) => {}
                Ok(n) => {
                    let mut out = Vec::new();
                    self.decoder.feed(&chunk[..n], &mut out);
                    self.pending.extend(out);
                    continue;
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(e.into()),
            }
            if Instant::now() >= deadline {
                return Ok(None);
            }
        }
    }
}

/// In-memory transport: one end of a [`MemoryTransport::pair`].
#[derive(Debug)]
pub struct MemoryTransport {
    tx: mpsc::Sender<Vec<u8>>,
    rx: mpsc::Receiver<Vec<u8>>,
}

impl MemoryTransport {
    /// Two connected ends.
    pub fn pair() -> (Self, Self) {
        let (ta, rb) = mpsc::channel();
        let (tb, ra) = mpsc::channel();
        (Self { tx: ta, rx: ra }, Self { tx: tb, rx: rb })
    }
}

impl Transport for MemoryTransport {
    fn send(&mut self, frame: &[u8]) -> Result<()> {
        // A dropped peer behaves like an unplugged cable: frames are lost.
        let _ = self.tx.send(frame.to_vec());
        Ok(())
    }

    fn recv_into(&mut self, buf: &mut [u8], timeout: Duration) -> Result<Option<usize>> {
        let r = if timeout.is_zero() {
            self.rx.try_recv().ok()
        } else {
            self.rx.recv_timeout(timeout).ok()
        };
        Ok(r.map(|f| {
            let n = f.len().min(buf.len());
            buf[..n].copy_from_slice(&f[..n]);
            n
        }))
    }
}

/// Open the host side of a transport from an address:
/// `udp://HOST:PORT` or `serial:///dev/PATH\[?baud=N\]` (default 921600 baud).
pub fn open_host_transport(addr: &str) -> Result<Box<dyn Transport>> {
    if let Some(rest) = addr.strip_prefix("udp://") {
        Ok(Box::new(UdpTransport::connect(rest)?))
    } else if let Some(rest) = addr.strip_prefix("serial://") {
        let (path, baud) = match rest.split_once("?baud=") {
            Some((p, b)) => (
                p,
                b.parse::<u32>()
                    .map_err(|_| BridgeError::Address(addr.to_owned()))?,
            ),
            None => (rest, 921_600),
        };
        if path.is_empty() {
            return Err(BridgeError::Address(addr.to_owned()));
        }
        Ok(Box::new(SerialTransport::open(path, baud)?))
    } else {
        Err(BridgeError::Address(addr.to_owned()))
    }
}

/// Parse `udp://HOST:PORT` (or a bare `HOST:PORT`) into the socket address string.
pub fn parse_udp_addr(addr: &str) -> Result<String> {
    let rest = addr.strip_prefix("udp://").unwrap_or(addr);
    resolve(rest)?;
    Ok(rest.to_owned())
}

/// Scratch buffer size for [`Transport::recv_into`].
pub const RECV_BUF_LEN: usize = MAX_FRAME_LEN;

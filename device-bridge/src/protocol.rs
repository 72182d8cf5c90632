//! Versioned little-endian binary frames between host and rig; see `PROTOCOL.md` for the
//! normative description (byte offsets, CRC, sequencing, timing, enable/fault semantics).
//!
//! This module is pure: [`encode_status`]/[`encode_command`] build frames, [`decode`]
//! validates one frame, [`FrameReceiver`] adds sequence checking and per-class reject
//! counters, and [`SlipEncoder`]/[`SlipDecoder`] frame the bytes on a serial stream.
//! Physical units stay SI in the frame structs except where the wire fixes another
//! representation (counts, µs, f32 volts); the conversion happens here and in
//! [`crate::sensor`].

use serde::{Deserialize, Serialize};

/// Frame magic, the ASCII bytes "VES2" on the wire (u32 LE 0x3253_4556).
pub const MAGIC: u32 = u32::from_le_bytes(*b"VES2");
/// Protocol version carried in byte 4.
pub const VERSION: u8 = 1;
/// Size of the common header \[bytes\].
pub const HEADER_LEN: usize = 20;
/// Total size of a status frame \[bytes\].
pub const STATUS_LEN: usize = 76;
/// Total size of a command frame \[bytes\].
pub const COMMAND_LEN: usize = 40;
/// Largest frame any receiver accepts \[bytes\].
pub const MAX_FRAME_LEN: usize = 256;

/// Status flag: linear motor energised.
pub const STATUS_LINEAR_ENABLED: u32 = 1 << 0;
/// Status flag: rotary motor energised.
pub const STATUS_ROTARY_ENABLED: u32 = 1 << 1;
/// Status flag: a firmware fault is latched (code in `fault_code`).
pub const STATUS_FAULT_LATCHED: u32 = 1 << 2;
/// Status flag: emergency stop latched.
pub const STATUS_ESTOP_LATCHED: u32 = 1 << 3;
/// Status flag: the firmware's command watchdog expired.
pub const STATUS_COMMAND_TIMEOUT: u32 = 1 << 4;
/// Status flag: a force-sensor channel is at full scale.
pub const STATUS_SENSOR_SATURATED: u32 = 1 << 5;
/// Status flags: roller i slipping (bit 8 + i); simulator only, real firmware sends 0.
pub const STATUS_ROLLER_SLIP_SHIFT: u32 = 8;

/// Command flag: energise the linear motor.
pub const CMD_ENABLE_LINEAR: u32 = 1 << 0;
/// Command flag: energise the rotary motor.
pub const CMD_ENABLE_ROTARY: u32 = 1 << 1;
/// Command flag: clear latched firmware faults (acted on at the rising edge).
pub const CMD_FAULT_RESET: u32 = 1 << 2;
/// Command flag: emergency stop (latches in the firmware).
pub const CMD_ESTOP: u32 = 1 << 3;
/// Command flag: zero the encoder counters (rising edge).
pub const CMD_ZERO_ENCODERS: u32 = 1 << 4;

/// Firmware fault code: none.
pub const FAULT_NONE: u16 = 0;
/// Firmware fault code: no valid command within the command timeout.
pub const FAULT_COMMAND_TIMEOUT: u16 = 1;
/// Firmware fault code: emergency stop.
pub const FAULT_ESTOP: u16 = 2;
/// Firmware fault code: motor over-current / driver fault.
pub const FAULT_DRIVER: u16 = 3;

/// Frame type byte.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FrameType {
    /// Rig → host status (0x01).
    Status = 0x01,
    /// Host → rig command (0x02).
    Command = 0x02,
}

/// Rig → host status frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct StatusFrame {
    /// Sequence number.
    pub seq: u32,
    /// Rig clock \[µs\].
    pub timestamp_us: u64,
    /// Encoder counts \[insertion, roll\].
    pub encoder_counts: [i64; 2],
    /// Raw force-sensor channels \[counts\] Fx, Fy, Fz, Mx, My, Mz.
    pub force_raw: [i32; 6],
    /// `STATUS_*` bits.
    pub flags: u32,
    /// `FAULT_*` code of the latched firmware fault.
    pub fault_code: u16,
    /// Sequence number of the last valid command the rig applied.
    pub last_command_seq: u32,
}

/// Host → rig command frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct CommandFrame {
    /// Sequence number.
    pub seq: u32,
    /// Host clock \[µs\].
    pub timestamp_us: u64,
    /// Terminal voltages \[linear, rotary\] \[V\].
    pub motor_voltage_v: [f32; 2],
    /// `CMD_*` bits.
    pub flags: u32,
    /// Sequence number of the last status frame the host used.
    pub last_status_seq: u32,
}

/// A decoded frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Frame {
    /// Rig → host.
    Status(StatusFrame),
    /// Host → rig.
    Command(CommandFrame),
}

impl Frame {
    /// The frame's sequence number.
    pub fn seq(&self) -> u32 {
        match self {
            Frame::Status(s) => s.seq,
            Frame::Command(c) => c.seq,
        }
    }
}

/// Why a frame was dropped; each class has a counter in [`RxCounters`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum RejectReason {
    /// Shorter than the header, or length field ≠ bytes received ≠ size of the type.
    BadLength,
    /// First four bytes are not "VES2".
    BadMagic,
    /// Unsupported protocol version.
    BadVersion,
    /// Unknown frame type, or a type this receiver does not accept.
    BadType,
    /// CRC-32 mismatch.
    BadCrc,
    /// A field has a forbidden value (non-finite voltage).
    BadValue,
    /// Sequence number not newer than the last accepted one (duplicate, reordered, replayed).
    OutOfOrder,
}

impl std::fmt::Display for RejectReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            RejectReason::BadLength => "wrong length",
            RejectReason::BadMagic => "wrong magic",
            RejectReason::BadVersion => "unsupported version",
            RejectReason::BadType => "wrong frame type",
            RejectReason::BadCrc => "CRC mismatch",
            RejectReason::BadValue => "forbidden field value",
            RejectReason::OutOfOrder => "out-of-order sequence number",
        })
    }
}

const fn make_crc_table() -> [u32; 256] {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                0xEDB8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}

static CRC_TABLE: [u32; 256] = make_crc_table();

/// CRC-32/IEEE 802.3 (reflected polynomial 0xEDB88320, init 0xFFFFFFFF, final XOR
/// 0xFFFFFFFF; the zlib/Ethernet CRC). `crc32(b"123456789") == 0xCBF43926`.
pub fn crc32(data: &[u8]) -> u32 {
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c = CRC_TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    !c
}

fn header(buf: &mut Vec<u8>, ty: FrameType, len: usize, seq: u32, ts: u64) {
    buf.extend_from_slice(&MAGIC.to_le_bytes());
    buf.push(VERSION);
    buf.push(ty as u8);
    buf.extend_from_slice(&(len as u16).to_le_bytes());
    buf.extend_from_slice(&seq.to_le_bytes());
    buf.extend_from_slice(&ts.to_le_bytes());
}

fn finish(mut buf: Vec<u8>) -> Vec<u8> {
    let c = crc32(&buf);
    buf.extend_from_slice(&c.to_le_bytes());
    buf
}

/// Serialise a status frame (76 bytes).
pub fn encode_status(s: &StatusFrame) -> Vec<u8> {
    let mut b = Vec::with_capacity(STATUS_LEN);
    header(&mut b, FrameType::Status, STATUS_LEN, s.seq, s.timestamp_us);
    for c in s.encoder_counts {
        b.extend_from_slice(&c.to_le_bytes());
    }
    for f in s.force_raw {
        b.extend_from_slice(&f.to_le_bytes());
    }
    b.extend_from_slice(&s.flags.to_le_bytes());
    b.extend_from_slice(&s.fault_code.to_le_bytes());
    b.extend_from_slice(&0u16.to_le_bytes());
    b.extend_from_slice(&s.last_command_seq.to_le_bytes());
    finish(b)
}

/// Serialise a command frame (40 bytes).
pub fn encode_command(c: &CommandFrame) -> Vec<u8> {
    let mut b = Vec::with_capacity(COMMAND_LEN);
    header(
        &mut b,
        FrameType::Command,
        COMMAND_LEN,
        c.seq,
        c.timestamp_us,
    );
    for v in c.motor_voltage_v {
        b.extend_from_slice(&v.to_le_bytes());
    }
    b.extend_from_slice(&c.flags.to_le_bytes());
    b.extend_from_slice(&c.last_status_seq.to_le_bytes());
    finish(b)
}

fn u16_at(b: &[u8], o: usize) -> u16 {
    u16::from_le_bytes([b[o], b[o + 1]])
}
fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(b[o..o + 4].try_into().expect("4 bytes"))
}
fn u64_at(b: &[u8], o: usize) -> u64 {
    u64::from_le_bytes(b[o..o + 8].try_into().expect("8 bytes"))
}

/// Validate and parse one complete frame. Checks, in this order: length ≥ header, magic,
/// version, type, length field = size of the type = bytes given, CRC, field values.
/// Never panics, whatever the input.
pub fn decode(b: &[u8]) -> Result<Frame, RejectReason> {
    if b.len() < HEADER_LEN {
        return Err(RejectReason::BadLength);
    }
    if u32_at(b, 0) != MAGIC {
        return Err(RejectReason::BadMagic);
    }
    if b[4] != VERSION {
        return Err(RejectReason::BadVersion);
    }
    let (ty, want) = match b[5] {
        0x01 => (FrameType::Status, STATUS_LEN),
        0x02 => (FrameType::Command, COMMAND_LEN),
        _ => return Err(RejectReason::BadType),
    };
    if u16_at(b, 6) as usize != want || b.len() != want {
        return Err(RejectReason::BadLength);
    }
    let body = &b[..want - 4];
    if crc32(body) != u32_at(b, want - 4) {
        return Err(RejectReason::BadCrc);
    }
    let seq = u32_at(b, 8);
    let timestamp_us = u64_at(b, 12);
    Ok(match ty {
        FrameType::Status => {
            let mut force_raw = [0i32; 6];
            for (i, f) in force_raw.iter_mut().enumerate() {
                *f = u32_at(b, 36 + 4 * i) as i32;
            }
            Frame::Status(StatusFrame {
                seq,
                timestamp_us,
                encoder_counts: [u64_at(b, 20) as i64, u64_at(b, 28) as i64],
                force_raw,
                flags: u32_at(b, 60),
                fault_code: u16_at(b, 64),
                last_command_seq: u32_at(b, 68),
            })
        }
        FrameType::Command => {
            let v = [f32::from_bits(u32_at(b, 20)), f32::from_bits(u32_at(b, 24))];
            if !v.iter().all(|x| x.is_finite()) {
                return Err(RejectReason::BadValue);
            }
            Frame::Command(CommandFrame {
                seq,
                timestamp_us,
                motor_voltage_v: v,
                flags: u32_at(b, 28),
                last_status_seq: u32_at(b, 32),
            })
        }
    })
}

/// True if `seq` is newer than `last` in serial-number arithmetic (RFC 1982, 32-bit):
/// the forward distance `seq − last (mod 2³²)` is in 1 ..= 2³¹ − 1.
pub fn seq_newer(seq: u32, last: u32) -> bool {
    let d = seq.wrapping_sub(last);
    d != 0 && d < 0x8000_0000
}

/// Per-class counters of a receiver.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RxCounters {
    /// Frames accepted.
    pub accepted: u64,
    /// Frames lost, inferred from gaps in accepted sequence numbers.
    pub lost: u64,
    /// Rejected: wrong length.
    pub bad_length: u64,
    /// Rejected: wrong magic.
    pub bad_magic: u64,
    /// Rejected: unsupported version.
    pub bad_version: u64,
    /// Rejected: wrong type.
    pub bad_type: u64,
    /// Rejected: CRC mismatch.
    pub bad_crc: u64,
    /// Rejected: forbidden field value.
    pub bad_value: u64,
    /// Rejected: out-of-order sequence.
    pub out_of_order: u64,
}

impl RxCounters {
    /// Sum of all rejects.
    pub fn rejected(&self) -> u64 {
        self.bad_length
            + self.bad_magic
            + self.bad_version
            + self.bad_type
            + self.bad_crc
            + self.bad_value
            + self.out_of_order
    }

    fn count(&mut self, r: RejectReason) {
        match r {
            RejectReason::BadLength => self.bad_length += 1,
            RejectReason::BadMagic => self.bad_magic += 1,
            RejectReason::BadVersion => self.bad_version += 1,
            RejectReason::BadType => self.bad_type += 1,
            RejectReason::BadCrc => self.bad_crc += 1,
            RejectReason::BadValue => self.bad_value += 1,
            RejectReason::OutOfOrder => self.out_of_order += 1,
        }
    }
}

/// Validating receiver for one direction: accepts only `expected` frames with a newer
/// sequence number than the last accepted one.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameReceiver {
    expected: FrameType,
    last_seq: Option<u32>,
    /// Counters by class.
    pub counters: RxCounters,
}

impl FrameReceiver {
    /// Receiver of frames of type `expected`.
    pub fn new(expected: FrameType) -> Self {
        Self {
            expected,
            last_seq: None,
            counters: RxCounters::default(),
        }
    }

    /// Forget the sequence history (peer restarted); the next valid frame is accepted.
    pub fn resync(&mut self) {
        self.last_seq = None;
    }

    /// Last accepted sequence number.
    pub fn last_seq(&self) -> Option<u32> {
        self.last_seq
    }

    /// Validate one frame; `Err` frames are counted and must be dropped.
    pub fn accept(&mut self, bytes: &[u8]) -> Result<Frame, RejectReason> {
        let r = decode(bytes).and_then(|f| {
            let ty = match f {
                Frame::Status(_) => FrameType::Status,
                Frame::Command(_) => FrameType::Command,
            };
            if ty != self.expected {
                return Err(RejectReason::BadType);
            }
            if let Some(last) = self.last_seq {
                if !seq_newer(f.seq(), last) {
                    return Err(RejectReason::OutOfOrder);
                }
            }
            Ok(f)
        });
        match r {
            Ok(f) => {
                if let Some(last) = self.last_seq {
                    self.counters.lost += f.seq().wrapping_sub(last) as u64 - 1;
                }
                self.last_seq = Some(f.seq());
                self.counters.accepted += 1;
                Ok(f)
            }
            Err(e) => {
                self.counters.count(e);
                Err(e)
            }
        }
    }
}

/// SLIP (RFC 1055) special bytes.
pub mod slip {
    /// Frame delimiter.
    pub const END: u8 = 0xC0;
    /// Escape.
    pub const ESC: u8 = 0xDB;
    /// Escaped END.
    pub const ESC_END: u8 = 0xDC;
    /// Escaped ESC.
    pub const ESC_ESC: u8 = 0xDD;
}

/// SLIP encoder: END, escaped payload, END.
#[derive(Debug, Clone, Copy, Default)]
pub struct SlipEncoder;

impl SlipEncoder {
    /// Encode one frame for a byte stream.
    pub fn encode(frame: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(frame.len() + 8);
        out.push(slip::END);
        for &b in frame {
            match b {
                slip::END => out.extend_from_slice(&[slip::ESC, slip::ESC_END]),
                slip::ESC => out.extend_from_slice(&[slip::ESC, slip::ESC_ESC]),
                _ => out.push(b),
            }
        }
        out.push(slip::END);
        out
    }
}

/// Streaming SLIP decoder. Empty frames (back-to-back END) are skipped; frames longer than
/// [`MAX_FRAME_LEN`] and invalid escapes are discarded and counted.
#[derive(Debug, Clone, Default)]
pub struct SlipDecoder {
    buf: Vec<u8>,
    esc: bool,
    broken: bool,
    /// Frames discarded for overflow or a bad escape.
    pub discarded: u64,
}

impl SlipDecoder {
    /// New decoder (the stream may start mid-frame: bytes before the first END form a frame
    /// that fails validation and is dropped by the receiver).
    pub fn new() -> Self {
        Self::default()
    }

    /// Feed bytes; complete frames are appended to `out`.
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<Vec<u8>>) {
        for &b in bytes {
            if b == slip::END {
                if !self.broken && !self.esc && !self.buf.is_empty() {
                    out.push(std::mem::take(&mut self.buf));
                } else if self.broken || self.esc {
                    self.discarded += 1;
                }
                self.buf.clear();
                self.esc = false;
                self.broken = false;
                continue;
            }
            if self.broken {
                continue;
            }
            let byte = if self.esc {
                self.esc = false;
                match b {
                    slip::ESC_END => slip::END,
                    slip::ESC_ESC => slip::ESC,
                    _ => {
                        self.broken = true;
                        continue;
                    }
                }
            } else if b == slip::ESC {
                self.esc = true;
                continue;
            } else {
                b
            };
            if self.buf.len() >= MAX_FRAME_LEN {
                self.broken = true;
                self.buf.clear();
                continue;
            }
            self.buf.push(byte);
        }
    }
}

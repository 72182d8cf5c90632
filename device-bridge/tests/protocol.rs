//! Wire protocol: round trips, CRC, every reject class, sequence handling, fuzzing, SLIP.

use proptest::prelude::*;
use ves_device_bridge::protocol::*;

fn status(seq: u32) -> StatusFrame {
    StatusFrame {
        seq,
        timestamp_us: 1_234_567,
        encoder_counts: [-42, 7_000_000_000],
        force_raw: [1, -2, 3, -4, 5, i32::MIN],
        flags: STATUS_LINEAR_ENABLED | STATUS_ROTARY_ENABLED,
        fault_code: FAULT_NONE,
        last_command_seq: seq.wrapping_sub(1),
    }
}

fn command(seq: u32) -> CommandFrame {
    CommandFrame {
        seq,
        timestamp_us: 99,
        motor_voltage_v: [1.5, -23.25],
        flags: CMD_ENABLE_LINEAR | CMD_ENABLE_ROTARY,
        last_status_seq: 3,
    }
}

#[test]
fn crc32_test_vector() {
    assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
    assert_eq!(crc32(b""), 0);
}

#[test]
fn frame_sizes_and_layout() {
    let s = encode_status(&status(5));
    assert_eq!(s.len(), STATUS_LEN);
    assert_eq!(&s[0..4], b"VES2");
    assert_eq!(s[4], VERSION);
    assert_eq!(s[5], 0x01);
    assert_eq!(u16::from_le_bytes([s[6], s[7]]) as usize, STATUS_LEN);
    assert_eq!(u32::from_le_bytes(s[8..12].try_into().unwrap()), 5);
    assert_eq!(i64::from_le_bytes(s[20..28].try_into().unwrap()), -42);
    assert_eq!(i32::from_le_bytes(s[56..60].try_into().unwrap()), i32::MIN);
    assert_eq!(
        u32::from_le_bytes(s[72..76].try_into().unwrap()),
        crc32(&s[..72])
    );
    let c = encode_command(&command(9));
    assert_eq!(c.len(), COMMAND_LEN);
    assert_eq!(c[5], 0x02);
    assert_eq!(f32::from_le_bytes(c[24..28].try_into().unwrap()), -23.25);
    assert_eq!(
        u32::from_le_bytes(c[36..40].try_into().unwrap()),
        crc32(&c[..36])
    );
}

/// The golden command frame printed in PROTOCOL.md.
#[test]
fn protocol_md_example_frame() {
    let c = CommandFrame {
        seq: 1,
        timestamp_us: 1000,
        motor_voltage_v: [1.0, -0.5],
        flags: 3,
        last_status_seq: 1,
    };
    let hex: String = encode_command(&c)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let doc = include_str!("../PROTOCOL.md");
    assert!(
        doc.contains(&hex),
        "PROTOCOL.md must show the example frame {hex}"
    );
}

fn recv(ty: FrameType) -> FrameReceiver {
    FrameReceiver::new(ty)
}

#[test]
fn every_malformed_class_is_rejected_and_counted() {
    let good = encode_status(&status(10));
    let mut rx = recv(FrameType::Status);
    assert!(rx.accept(&good).is_ok());

    // Bad CRC: flip one payload bit.
    let mut b = encode_status(&status(11));
    b[30] ^= 0x10;
    assert_eq!(rx.accept(&b), Err(RejectReason::BadCrc));
    // Bad magic.
    let mut b = encode_status(&status(12));
    b[0] = b'X';
    assert_eq!(rx.accept(&b), Err(RejectReason::BadMagic));
    // Bad version (CRC recomputed so only the version is wrong).
    let mut b = encode_status(&status(13));
    b[4] = 2;
    let c = crc32(&b[..STATUS_LEN - 4]);
    b[STATUS_LEN - 4..].copy_from_slice(&c.to_le_bytes());
    assert_eq!(rx.accept(&b), Err(RejectReason::BadVersion));
    // Bad type: unknown, and a command arriving at the status receiver.
    let mut b = encode_status(&status(14));
    b[5] = 0x7F;
    assert_eq!(rx.accept(&b), Err(RejectReason::BadType));
    assert_eq!(
        rx.accept(&encode_command(&command(15))),
        Err(RejectReason::BadType)
    );
    // Bad length: truncated, extended, length field wrong, shorter than a header.
    let b = encode_status(&status(16));
    assert_eq!(
        rx.accept(&b[..STATUS_LEN - 1]),
        Err(RejectReason::BadLength)
    );
    let mut long = b.clone();
    long.push(0);
    assert_eq!(rx.accept(&long), Err(RejectReason::BadLength));
    let mut b2 = b.clone();
    b2[6] = 75;
    assert_eq!(rx.accept(&b2), Err(RejectReason::BadLength));
    assert_eq!(rx.accept(&b[..10]), Err(RejectReason::BadLength));
    assert_eq!(rx.accept(&[]), Err(RejectReason::BadLength));
    // Out of order: duplicate and older.
    assert_eq!(rx.accept(&good), Err(RejectReason::OutOfOrder));
    assert_eq!(
        rx.accept(&encode_status(&status(9))),
        Err(RejectReason::OutOfOrder)
    );
    // A newer frame is still accepted after all that; the gap is counted as lost.
    assert!(rx.accept(&encode_status(&status(20))).is_ok());

    let c = rx.counters;
    assert_eq!(c.accepted, 2);
    assert_eq!(c.bad_crc, 1);
    assert_eq!(c.bad_magic, 1);
    assert_eq!(c.bad_version, 1);
    assert_eq!(c.bad_type, 2);
    assert_eq!(c.bad_length, 5);
    assert_eq!(c.out_of_order, 2);
    assert_eq!(c.lost, 9);
    assert_eq!(c.rejected(), 12);
}

#[test]
fn non_finite_voltage_is_rejected() {
    let mut rx = recv(FrameType::Command);
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut c = command(1);
        c.motor_voltage_v[1] = v;
        assert_eq!(rx.accept(&encode_command(&c)), Err(RejectReason::BadValue));
    }
    assert_eq!(rx.counters.bad_value, 3);
    assert_eq!(rx.counters.accepted, 0);
}

#[test]
fn sequence_wraps_around() {
    assert!(seq_newer(0, u32::MAX));
    assert!(seq_newer(5, u32::MAX - 5));
    assert!(!seq_newer(u32::MAX, 0));
    assert!(!seq_newer(7, 7));
    assert!(!seq_newer(7u32.wrapping_add(0x8000_0000), 7));
    let mut rx = recv(FrameType::Status);
    for s in [u32::MAX - 2, u32::MAX - 1, u32::MAX, 0, 1, 2] {
        assert!(rx.accept(&encode_status(&status(s))).is_ok(), "seq {s}");
    }
    assert_eq!(
        rx.accept(&encode_status(&status(u32::MAX))),
        Err(RejectReason::OutOfOrder)
    );
    assert_eq!(rx.counters.lost, 0);
}

#[test]
fn slip_stream_with_noise_resynchronises() {
    let frames: Vec<Vec<u8>> = (1..=5).map(|i| encode_status(&status(i))).collect();
    let mut stream = vec![0x11, 0x22, slip::ESC, 0x01]; // garbage before the first END
    for f in &frames {
        stream.extend(SlipEncoder::encode(f));
    }
    let mut dec = SlipDecoder::new();
    let mut out = Vec::new();
    for chunk in stream.chunks(7) {
        dec.feed(chunk, &mut out);
    }
    let mut rx = recv(FrameType::Status);
    let ok = out.iter().filter(|f| rx.accept(f).is_ok()).count();
    assert_eq!(ok, 5);
    assert!(
        rx.counters.rejected() + dec.discarded >= 1,
        "the garbage prefix was dropped"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn status_round_trip(seq in any::<u32>(), ts in any::<u64>(), e0 in any::<i64>(), e1 in any::<i64>(),
                         f in proptest::array::uniform6(any::<i32>()), flags in any::<u32>(),
                         code in any::<u16>(), lc in any::<u32>()) {
        let s = StatusFrame { seq, timestamp_us: ts, encoder_counts: [e0, e1], force_raw: f, flags, fault_code: code, last_command_seq: lc };
        prop_assert_eq!(decode(&encode_status(&s)), Ok(Frame::Status(s)));
    }

    #[test]
    fn command_round_trip(seq in any::<u32>(), ts in any::<u64>(), v0 in -100.0f32..100.0, v1 in -100.0f32..100.0,
                          flags in any::<u32>(), ls in any::<u32>()) {
        let c = CommandFrame { seq, timestamp_us: ts, motor_voltage_v: [v0, v1], flags, last_status_seq: ls };
        prop_assert_eq!(decode(&encode_command(&c)), Ok(Frame::Command(c)));
    }

    /// Any single-bit flip of a valid frame is rejected (CRC-32 detects all 1-bit errors).
    #[test]
    fn single_bit_flips_are_rejected(seq in any::<u32>(), bit in 0usize..(STATUS_LEN * 8)) {
        let mut b = encode_status(&status(seq));
        b[bit / 8] ^= 1 << (bit % 8);
        prop_assert!(decode(&b).is_err());
    }

    /// Arbitrary bytes never panic the parser, the receiver or the SLIP decoder, and are
    /// (with overwhelming probability) rejected.
    #[test]
    fn fuzz_arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        let _ = decode(&bytes);
        let mut rx = FrameReceiver::new(FrameType::Command);
        let _ = rx.accept(&bytes);
        prop_assert_eq!(rx.counters.accepted + rx.counters.rejected(), 1);
        let mut dec = SlipDecoder::new();
        let mut out = Vec::new();
        dec.feed(&bytes, &mut out);
        for f in &out { let _ = decode(f); prop_assert!(f.len() <= MAX_FRAME_LEN); }
    }

    /// Valid frames with a mutated header still never panic and keep the right class.
    #[test]
    fn fuzz_mutated_valid_frames(seq in any::<u32>(), pos in 0usize..COMMAND_LEN, val in any::<u8>()) {
        let mut b = encode_command(&command(seq));
        let orig = b[pos];
        b[pos] = val;
        let r = decode(&b);
        if val == orig { prop_assert!(r.is_ok()); } else { prop_assert!(r.is_err()); }
    }

    #[test]
    fn slip_round_trip(frames in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 1..100), 1..8)) {
        let mut stream = Vec::new();
        for f in &frames { stream.extend(SlipEncoder::encode(f)); }
        let mut dec = SlipDecoder::new();
        let mut out = Vec::new();
        dec.feed(&stream, &mut out);
        prop_assert_eq!(out, frames);
    }
}

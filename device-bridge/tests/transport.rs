//! Transports: UDP loopback against the real-time virtual rig (bounded < 5 s), a serial
//! pseudo-terminal pair with SLIP, and the in-memory pair.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ves_device_bridge::config::RigConfig;
use ves_device_bridge::protocol::*;
use ves_device_bridge::script::{HandMode, HandScript, Profile};
use ves_device_bridge::servo::ServoMode;
use ves_device_bridge::transport::{
    MemoryTransport, SerialTransport, Transport, UdpTransport, RECV_BUF_LEN,
};
use ves_device_bridge::{HostController, VirtualRigServer};

/// Virtual rig on 127.0.0.1, ephemeral port; the host controller exchanges 300 status/command
/// pairs with it, plus one malformed datagram of each class that the rig must drop and count.
/// Bounded: the rig stops itself after 4 s and the client gives up after 4 s.
#[test]
fn udp_loopback_with_virtual_rig() {
    let mut cfg = RigConfig::default();
    // Shared CI cores: tolerate scheduling hiccups of the test process itself.
    cfg.safety.rig_frame_timeout_s = 0.05;
    cfg.protocol.command_timeout_s = 0.2;
    cfg.safety.tare_samples = 20;
    let script = HandScript {
        mode: HandMode::Position,
        insertion: Profile::Sine {
            offset: 0.0,
            amplitude: 0.01,
            frequency_hz: 1.0,
            phase_rad: 0.0,
        },
        roll: Profile::Constant { value: 0.0 },
    };
    let server = VirtualRigServer::bind(&cfg, script, "udp://127.0.0.1:0").unwrap();
    let addr = server.local_addr().unwrap();
    assert_ne!(addr.port(), 0);
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let rig_thread = std::thread::spawn(move || server.run(Some(Duration::from_secs(4)), &stop2));

    let mut udp = UdpTransport::connect(&addr.to_string()).unwrap();
    let mut host = HostController::new(&cfg).unwrap();
    host.set_mode(ServoMode::Free);
    host.request_enable(true);
    let mut rx = FrameReceiver::new(FrameType::Status);
    let t0 = Instant::now();
    let now = || t0.elapsed().as_secs_f64();

    // Malformed datagrams first: wrong magic, bad CRC, wrong type, short, NaN voltage.
    let good = encode_command(&CommandFrame {
        seq: 1,
        ..Default::default()
    });
    let mut bad_magic = good.clone();
    bad_magic[0] ^= 1;
    let mut bad_crc = good.clone();
    bad_crc[21] ^= 1;
    let wrong_type = encode_status(&StatusFrame {
        seq: 1,
        ..Default::default()
    });
    let nan = encode_command(&CommandFrame {
        seq: 1,
        motor_voltage_v: [f32::NAN, 0.0],
        ..Default::default()
    });
    for b in [
        &bad_magic[..],
        &bad_crc[..],
        &wrong_type[..],
        &good[..10],
        &nan[..],
    ] {
        udp.send(b).unwrap();
    }
    // Kick off: the rig replies to the source of the last valid command.
    udp.send(&encode_command(&host.cycle(now()))).unwrap();

    let mut buf = [0u8; RECV_BUF_LEN];
    let mut exchanged = 0;
    let mut max_depth: f64 = 0.0;
    while exchanged < 300 && t0.elapsed() < Duration::from_secs(4) {
        let Some(n) = udp.recv_into(&mut buf, Duration::from_millis(50)).unwrap() else {
            // Lost datagram or rig not yet replying: poke it again.
            udp.send(&encode_command(&host.cycle(now()))).unwrap();
            continue;
        };
        if let Ok(Frame::Status(st)) = rx.accept(&buf[..n]) {
            host.on_status(now(), &st);
            let cmd = host.cycle(now());
            udp.send(&encode_command(&cmd)).unwrap();
            exchanged += 1;
            if let Some(m) = host.measurement() {
                max_depth = max_depth.max(m.depth_m.abs());
            }
        }
    }
    let elapsed = t0.elapsed();
    stop.store(true, Ordering::Relaxed);
    let stats = rig_thread.join().unwrap().unwrap();
    eprintln!(
        "UDP loopback: {exchanged} exchanges in {:.3} s; rig sent {}, accepted {} commands, rejected {:?}; host rx {:?}; overruns {}, max lateness {:.2} ms; fault {:?}",
        elapsed.as_secs_f64(),
        stats.status_sent,
        stats.rx.accepted,
        (stats.rx.bad_magic, stats.rx.bad_crc, stats.rx.bad_type, stats.rx.bad_length, stats.rx.bad_value),
        rx.counters,
        stats.overruns,
        stats.max_lateness_s * 1e3,
        host.safety().fault()
    );
    assert_eq!(exchanged, 300);
    assert!(elapsed < Duration::from_secs(5));
    assert!(stats.rx.accepted >= 300);
    assert_eq!(stats.rx.bad_magic, 1);
    assert_eq!(stats.rx.bad_crc, 1);
    assert_eq!(stats.rx.bad_type, 1);
    assert_eq!(stats.rx.bad_length, 1);
    assert_eq!(stats.rx.bad_value, 1);
    assert_eq!(rx.counters.rejected(), 0);
    assert!(host.started(), "start-up completed over the wire");
    assert!(
        max_depth > 1e-3,
        "scope motion seen through the encoders: {max_depth}"
    );
}

/// Serial transport over a pseudo-terminal pair: SLIP frames survive the tty in both
/// directions, including payload bytes equal to the SLIP specials.
#[cfg(unix)]
#[test]
fn serial_pty_pair_carries_slip_frames() {
    let (a, b) = match serialport::TTYPort::pair() {
        Ok(p) => p,
        Err(e) => {
            eprintln!("no pseudo-terminals here ({e}); skipping");
            return;
        }
    };
    let mut host = SerialTransport::from_port(Box::new(a));
    let mut rig = SerialTransport::from_port(Box::new(b));
    let mut buf = [0u8; RECV_BUF_LEN];
    for seq in 1..=20u32 {
        let st = StatusFrame {
            seq,
            force_raw: [0xC0, 0xDB, 0xDBC0, -1, 0, 7],
            ..Default::default()
        };
        rig.send(&encode_status(&st)).unwrap();
        let n = host
            .recv_into(&mut buf, Duration::from_millis(500))
            .unwrap()
            .expect("status over pty");
        assert_eq!(decode(&buf[..n]), Ok(Frame::Status(st)));
        let c = CommandFrame {
            seq,
            motor_voltage_v: [f32::from_bits(0xC0DB_C0DB), 1.0],
            ..Default::default()
        };
        host.send(&encode_command(&c)).unwrap();
        let n = rig
            .recv_into(&mut buf, Duration::from_millis(500))
            .unwrap()
            .expect("command over pty");
        assert_eq!(&buf[..n], &encode_command(&c)[..]);
    }
    assert_eq!(
        host.recv_into(&mut buf, Duration::from_millis(5)).unwrap(),
        None
    );
}

#[test]
fn memory_pair_round_trip() {
    let (mut a, mut b) = MemoryTransport::pair();
    let mut buf = [0u8; RECV_BUF_LEN];
    assert_eq!(b.recv_into(&mut buf, Duration::ZERO).unwrap(), None);
    a.send(b"hello").unwrap();
    assert_eq!(
        b.recv_into(&mut buf, Duration::from_millis(10)).unwrap(),
        Some(5)
    );
    assert_eq!(&buf[..5], b"hello");
}

#[test]
fn bad_addresses_are_rejected() {
    assert!(ves_device_bridge::transport::open_host_transport("tcp://1.2.3.4:5").is_err());
    assert!(ves_device_bridge::transport::open_host_transport("serial://").is_err());
    assert!(
        ves_device_bridge::transport::open_host_transport("serial:///dev/x?baud=fast").is_err()
    );
    let e = VirtualRigServer::bind(
        &RigConfig::default(),
        HandScript::default(),
        "udp://no-such-host-xyz:",
    )
    .unwrap_err();
    assert!(e.to_string().contains("bad address"), "{e}");
}

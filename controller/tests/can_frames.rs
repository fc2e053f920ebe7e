//! CAN encodings against a production car's DBC and the known-good frames of
//! `testdata/can/README.md` (computed there with cantools).

use std::path::Path;

use controller::can::{CanError, CanFrame, ChecksumKind, ChecksumSpec, FrameSpec};

const PRIUS: &str = "../testdata/can/toyota_prius_2010_pt.dbc";
const NODSU: &str = "../testdata/can/toyota_nodsu_pt.dbc";
const KNOWN: [(u64, f64, &str); 5] = [
    (0, -1500.0, "2E4#81FA24008D000000"),
    (1, -1.0, "2E4#83FFFF006F000000"),
    (2, 0.0, "2E4#8500000073000000"),
    (3, 345.0, "2E4#87015900CF000000"),
    (4, 1500.0, "2E4#8905DC0058000000"),
];

fn lka_from_dbc() -> FrameSpec {
    let mut spec = FrameSpec::from_dbc_file(Path::new(PRIUS), "STEERING_LKA")
        .expect("STEERING_LKA in the DBC");
    spec.counter = Some("COUNTER".into());
    spec.checksum = Some(ChecksumSpec {
        signal: "CHECKSUM".into(),
        kind: ChecksumKind::ToyotaSum,
    });
    spec.constants = [
        ("STEER_REQUEST", 1.0),
        ("SET_ME_1", 1.0),
        ("LKA_STATE", 0.0),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    spec.validate().expect("valid");
    spec
}

/// `given`, and 0 for every other signal of STEERING_LTA (which no default fills).
fn lta_values(spec: &FrameSpec, given: (&'static str, f64)) -> Vec<(String, f64)> {
    spec.signals
        .iter()
        .map(|s| {
            if s.name == given.0 {
                (s.name.clone(), given.1)
            } else {
                (s.name.clone(), 0.0)
            }
        })
        .collect()
}

fn encode_lta(spec: &FrameSpec, given: (&'static str, f64)) -> Result<CanFrame, CanError> {
    let values = lta_values(spec, given);
    let refs: Vec<(&str, f64)> = values.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    spec.encode(&refs, 0)
}

fn lka_from_ron() -> FrameSpec {
    let text =
        std::fs::read_to_string("frames/toyota_steering_lka.ron").expect("frame description");
    FrameSpec::from_ron(&text).expect("valid frame description")
}

#[test]
fn dbc_and_ron_descriptions_give_the_known_good_frames() {
    let (dbc, ron) = (lka_from_dbc(), lka_from_ron());
    assert_eq!(dbc.id, 0x2E4);
    for (counter, torque, want) in KNOWN {
        let a = dbc
            .encode(&[("STEER_TORQUE_CMD", torque)], counter)
            .expect("encodes");
        let b = ron
            .encode(&[("STEER_TORQUE_CMD", torque)], counter)
            .expect("encodes");
        assert_eq!(
            a.to_string(),
            want,
            "DBC, counter {counter}, torque {torque}"
        );
        assert_eq!(
            b.to_string(),
            want,
            "RON, counter {counter}, torque {torque}"
        );
    }
}

#[test]
fn known_frames_decode_with_a_valid_checksum() {
    let spec = lka_from_dbc();
    for (counter, torque, text) in KNOWN {
        let frame: CanFrame = text.parse().expect("frame");
        let d = spec.decode(&frame).expect("decodes");
        assert_eq!(d.get("STEER_TORQUE_CMD"), Some(torque));
        assert_eq!(d.get("COUNTER"), Some(counter as f64));
        assert_eq!(d.checksum_ok, Some(true));
        let mut broken = frame.clone();
        broken.data[1] ^= 0x01;
        assert_eq!(
            spec.decode(&broken).expect("decodes").checksum_ok,
            Some(false),
            "a flipped bit is caught"
        );
    }
}

#[test]
fn the_counter_wraps_at_its_width() {
    let spec = lka_from_dbc();
    let a = spec
        .encode(&[("STEER_TORQUE_CMD", -1500.0)], 64)
        .expect("encodes");
    assert_eq!(
        a.to_string(),
        "2E4#81FA24008D000000",
        "counter 64 is counter 0 in 6 bits"
    );
}

#[test]
fn steering_angle_frame_with_a_scale() {
    let spec = FrameSpec::from_dbc_file(Path::new(NODSU), "STEERING_LTA").expect("STEERING_LTA");
    assert_eq!(spec.id, 401);
    let f = encode_lta(&spec, ("STEER_ANGLE_CMD", -90.0)).expect("encodes");
    let angle = spec
        .decode(&f)
        .expect("decodes")
        .get("STEER_ANGLE_CMD")
        .expect("angle");
    // Quantised to the 0.0573 deg step.
    assert!((angle + 90.0).abs() <= 0.0573 / 2.0 + 1e-9, "{angle}");
    let e = encode_lta(&spec, ("STEER_ANGLE_CMD", 2000.0)).expect_err("beyond 16 signed bits");
    assert!(e.to_string().contains("STEER_ANGLE_CMD"), "{e}");
}

#[test]
fn bad_descriptions_are_refused_with_the_reason() {
    let text =
        std::fs::read_to_string("frames/toyota_steering_lka.ron").expect("frame description");
    let e = FrameSpec::from_ron(&text.replace("counter: \"COUNTER\"", "counter: \"COUNTR\""))
        .expect_err("unknown counter");
    assert_eq!(
        e.to_string(),
        "frame STEERING_LKA: counter signal COUNTR is not a signal of the frame"
    );
    let e =
        FrameSpec::from_ron(&text.replace("start_bit: 39, length: 8", "start_bit: 63, length: 16"))
            .expect_err("past the end");
    assert!(
        e.to_string()
            .contains("signal CHECKSUM runs past the 8 bytes"),
        "{e}"
    );
    let e = FrameSpec::from_ron(&text.replace("byte_order: BigEndian)", "byte_order: Big)"))
        .expect_err("bad order");
    assert!(e.to_string().contains("Big"), "{e}");
    let e = FrameSpec::from_dbc_file(Path::new(PRIUS), "NO_SUCH").expect_err("missing message");
    assert!(e.to_string().contains("no message NO_SUCH"), "{e}");
}

#[test]
fn a_dbc_range_is_enforced_where_it_fits_the_signal() {
    // STEER_ANGLE_CMD is [-540|540] on 16 signed bits of 0.0573 deg (+-1877 deg).
    let spec = FrameSpec::from_dbc_file(Path::new(NODSU), "STEERING_LTA").expect("STEERING_LTA");
    let angle = spec
        .signals
        .iter()
        .find(|s| s.name == "STEER_ANGLE_CMD")
        .expect("signal");
    assert_eq!(angle.range, Some((-540.0, 540.0)));
    // The same file's COUNTER says [0|255] on 6 bits: wider than its bits, so not enforced.
    assert!(
        spec.notes
            .iter()
            .any(|n| n.starts_with("signal COUNTER: the DBC's range [0|255]")),
        "{:?}",
        spec.notes
    );
    encode_lta(&spec, ("STEER_ANGLE_CMD", 540.0)).expect("the limit itself");
    encode_lta(&spec, ("STEER_ANGLE_CMD", -540.0)).expect("the limit itself");
    let e = encode_lta(&spec, ("STEER_ANGLE_CMD", 600.0)).expect_err("beyond the DBC's range");
    assert_eq!(
        e.to_string(),
        "frame STEERING_LTA, signal STEER_ANGLE_CMD: 600 is outside the signal's range [-540, 540]"
    );
}

#[test]
fn a_dbc_range_that_contradicts_its_type_is_noted_not_enforced() {
    let spec = FrameSpec::from_dbc_file(Path::new(PRIUS), "STEERING_LKA").expect("STEERING_LKA");
    let torque = spec
        .signals
        .iter()
        .find(|s| s.name == "STEER_TORQUE_CMD")
        .expect("signal");
    assert_eq!(torque.range, None);
    assert_eq!(
        spec.notes,
        ["signal STEER_TORQUE_CMD: the DBC's range [0|65535] does not fit its signed 16-bit type \
          (values [-32768, 32767]), so only the bits bound it"]
    );
    // The other signals keep theirs: COUNTER is [0|63].
    let counter = spec
        .signals
        .iter()
        .find(|s| s.name == "COUNTER")
        .expect("COUNTER");
    assert_eq!(counter.range, Some((0.0, 63.0)));
}

#[test]
fn a_described_range_must_be_an_interval_the_bits_carry() {
    let text = std::fs::read_to_string("frames/park_steering.ron").expect("frame description");
    let spec = FrameSpec::from_ron(&text).expect("valid");
    let e = spec
        .encode(&[("STEER_ANGLE_CMD", 720.1)], 0)
        .expect_err("past two turns");
    assert!(
        e.to_string()
            .contains("outside the signal's range [-720, 720]"),
        "{e}"
    );
    for bad in ["(720.0, -720.0)", "(-4000.0, 720.0)", "(-720.0, inf)"] {
        let e = FrameSpec::from_ron(&text.replace("(-720.0, 720.0)", bad)).expect_err(bad);
        assert!(
            e.to_string().contains("signal STEER_ANGLE_CMD has range"),
            "{bad}: {e}"
        );
    }
}

#[test]
fn an_omitted_signal_is_refused_by_name_unless_something_fills_it() {
    let spec = FrameSpec::from_dbc_file(Path::new(NODSU), "STEERING_LTA").expect("STEERING_LTA");
    // Only the angle: every other signal would have been sent as 0 without a word. (The
    // signals are in cantools' order, by their first bit.)
    let e = spec
        .encode(&[("STEER_ANGLE_CMD", 10.0)], 0)
        .expect_err("the other signals have no value");
    let CanError::Missing { signals, .. } = &e else {
        panic!("{e}");
    };
    assert_eq!(
        signals,
        &[
            "SETME_X1",
            "COUNTER",
            "STEER_REQUEST",
            "CLEAR_HOLD_STEERING_ALERT",
            "SETME_X3",
            "LKA_ACTIVE",
            "STEER_REQUEST_2",
            "PERCENTAGE",
            "TORQUE_WIND_DOWN",
            "ANGLE",
            "CHECKSUM",
        ]
    );
    assert!(
        e.to_string()
            .starts_with("frame STEERING_LTA: no value for SETME_X1, COUNTER,"),
        "{e}"
    );
    // A start value fills a signal: the same frame with start values for all but the angle.
    let mut with_starts = spec.clone();
    for s in &mut with_starts.signals {
        if s.name != "STEER_ANGLE_CMD" {
            s.start = Some(0.0);
        }
    }
    let a = with_starts
        .encode(&[("STEER_ANGLE_CMD", 10.0)], 0)
        .expect("start values fill the rest");
    let b = encode_lta(&spec, ("STEER_ANGLE_CMD", 10.0)).expect("all given");
    assert_eq!(a, b);
    // The shipped frames are filled by their constants, counter and checksum: the run loop
    // gives only the angle (and the stop request).
    let park =
        FrameSpec::from_ron(&std::fs::read_to_string("frames/park_steering.ron").expect("frame"))
            .expect("valid");
    park.encode(&[("STEER_ANGLE_CMD", 1.0), ("STOP_REQUEST", 0.0)], 3)
        .expect("the run loop's values suffice");
    let e = park
        .encode(&[("STEER_ANGLE_CMD", 1.0)], 3)
        .expect_err("the stop request has no default");
    assert!(e.to_string().contains("no value for STOP_REQUEST"), "{e}");
}

#[test]
fn the_park_frame_as_dbc_encodes_as_its_ron_description() {
    let ron =
        FrameSpec::from_ron(&std::fs::read_to_string("frames/park_steering.ron").expect("frame"))
            .expect("valid");
    let mut dbc = FrameSpec::from_dbc_file(Path::new("frames/park_steering.dbc"), "PARK_STEERING")
        .expect("the park DBC");
    assert!(dbc.notes.is_empty(), "{:?}", dbc.notes);
    // What a DBC cannot say: the checksum's kind (given as --checksum on the command line).
    dbc.checksum = Some(ChecksumSpec {
        signal: "CHECKSUM".into(),
        kind: ChecksumKind::Xor,
    });
    assert_eq!(
        (dbc.id, dbc.extended, dbc.dlc),
        (ron.id, ron.extended, ron.dlc)
    );
    for (a, b) in dbc.signals.iter().zip(&ron.signals) {
        assert_eq!(
            (
                &a.name,
                a.start_bit,
                a.length,
                a.byte_order,
                a.signed,
                a.scale,
                a.offset,
                &a.unit,
                &a.choices
            ),
            (
                &b.name,
                b.start_bit,
                b.length,
                b.byte_order,
                b.signed,
                b.scale,
                b.offset,
                &b.unit,
                &b.choices
            )
        );
        // The DBC declares [0|1] where the RON leaves the bits to bound a signal.
        assert_eq!(
            a.range.unwrap_or(a.bit_range()),
            b.range.unwrap_or(b.bit_range()),
            "{}",
            a.name
        );
    }
    assert_eq!(dbc.signals.len(), ron.signals.len());
    let mut frames = 0;
    for angle in [-720.0, -12.3, 0.0, 0.1, 45.6, 720.0] {
        for stop in [0.0, 1.0] {
            for counter in [0u64, 5, 15, 16, 33] {
                // The DBC's STEER_REQUEST comes from its start value (GenSigStartValue 1), the
                // RON's from its constant; the counter is a plain signal of the DBC.
                let a = dbc
                    .encode(
                        &[
                            ("STEER_ANGLE_CMD", angle),
                            ("STOP_REQUEST", stop),
                            ("COUNTER", (counter % 16) as f64),
                        ],
                        0,
                    )
                    .expect("DBC encodes");
                let b = ron
                    .encode(
                        &[("STEER_ANGLE_CMD", angle), ("STOP_REQUEST", stop)],
                        counter,
                    )
                    .expect("RON encodes");
                assert_eq!(a, b, "angle {angle}, stop {stop}, counter {counter}");
                assert_eq!(ron.decode(&a).expect("decodes").checksum_ok, Some(true));
                frames += 1;
            }
        }
    }
    assert_eq!(frames, 60);
}

#[test]
fn vpt_run_refuses_on_load_a_frame_with_a_signal_it_does_not_fill() {
    // The run loop gives the angle and the stop request; a frame with another signal that no
    // constant, counter, checksum or start value fills is refused when the vehicle loads, not
    // sent as 0 on the road.
    let dir = std::env::temp_dir().join(format!("vpt-can-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let frame = std::fs::read_to_string("frames/park_steering.ron").expect("frame").replace(
        "        (name: \"COUNTER\"",
        "        (name: \"HORN\", start_bit: 24, length: 1, byte_order: LittleEndian),\n        (name: \"COUNTER\"",
    );
    assert!(frame.contains("HORN"));
    let vehicle = std::fs::read_to_string("configs/vehicle.ron").expect("vehicle");
    for (name, text, refused) in [
        ("horn.ron", frame.clone(), true),
        (
            "horn-start.ron",
            frame.replace(
                "byte_order: LittleEndian),\n        (name: \"COUNTER\"",
                "byte_order: LittleEndian, start: 0.0),\n        (name: \"COUNTER\"",
            ),
            false,
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, text).expect("frame written");
        let cfg_text = vehicle.replace(
            "../frames/park_steering.ron",
            path.to_str().expect("utf-8 path"),
        );
        let cfg =
            controller::run::VehicleConfig::from_ron(&cfg_text, Path::new("configs/vehicle.ron"))
                .expect("the configuration reads");
        match cfg.assemble(Path::new("configs")) {
            Err(e) => {
                assert!(refused, "{name}: {e}");
                assert!(e.contains("frame PARK_STEERING: no value for HORN"), "{e}");
            }
            Ok(_) => assert!(!refused, "{name} was accepted"),
        }
    }
}

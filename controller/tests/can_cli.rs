//! `vpt can encode | decode`, as a vehicle engineer checks a frame description.

use std::process::Command;

const PRIUS: &str = "../testdata/can/toyota_prius_2010_pt.dbc";

fn vpt(args: &[&str]) -> (Option<i32>, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(args)
        .output()
        .expect("vpt runs");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn encode_the_known_good_frames_from_the_dbc_and_from_ron() {
    for (counter, torque, want) in [
        (0, -1500, "2E4#81FA24008D000000"),
        (3, 345, "2E4#87015900CF000000"),
        (4, 1500, "2E4#8905DC0058000000"),
    ] {
        let (code, out, err) = vpt(&[
            "can",
            "encode",
            "--dbc",
            PRIUS,
            "--message",
            "STEERING_LKA",
            "--checksum",
            "CHECKSUM=toyota",
            "STEER_REQUEST=1",
            "SET_ME_1=1",
            "LKA_STATE=0",
            &format!("COUNTER={counter}"),
            &format!("STEER_TORQUE_CMD={torque}"),
        ]);
        assert_eq!(code, Some(0), "{err}");
        assert_eq!(out.trim(), want);
        let (_, out, _) = vpt(&[
            "can",
            "encode",
            "--frame",
            "frames/toyota_steering_lka.ron",
            "--count",
            &counter.to_string(),
            &format!("STEER_TORQUE_CMD={torque}"),
        ]);
        assert_eq!(out.trim(), want);
    }
}

#[test]
fn decode_reports_values_and_checksum() {
    let (code, out, _) = vpt(&[
        "can",
        "decode",
        "--frame",
        "frames/toyota_steering_lka.ron",
        "2E4#83FFFF006F000000",
    ]);
    assert_eq!(code, Some(0));
    assert_eq!(
        out,
        "2E4#83FFFF006F000000 ::\nSTEERING_LKA(\n    STEER_REQUEST: 1,\n    COUNTER: 1,\n    \
         SET_ME_1: 1,\n    STEER_TORQUE_CMD: -1,\n    LKA_STATE: 0,\n    CHECKSUM: 111\n\
         ) checksum ok\n"
    );
    let (code, out, _) = vpt(&[
        "can",
        "decode",
        "--frame",
        "frames/toyota_steering_lka.ron",
        "2E4#83FFFF0070000000",
    ]);
    assert_eq!(code, Some(1));
    assert!(out.ends_with(") checksum WRONG\n"), "{out}");
}

#[test]
fn out_of_range_values_and_bad_input_are_refused() {
    let (code, _, err) = vpt(&[
        "can",
        "encode",
        "--dbc",
        PRIUS,
        "--message",
        "STEERING_LKA",
        "STEER_TORQUE_CMD=40000",
    ]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("STEER_TORQUE_CMD: 40000 is raw 40000, outside the signed 16-bit range"),
        "{err}"
    );
    let (code, _, err) = vpt(&[
        "can",
        "decode",
        "--dbc",
        PRIUS,
        "--message",
        "STEERING_LKA",
        "2E4#81FA",
    ]);
    assert_eq!(code, Some(1));
    assert!(err.contains("is not STEERING_LKA"), "{err}");
    let (code, _, err) = vpt(&["can", "encode", "--dbc", PRIUS, "--message", "NOPE"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("no message NOPE"), "{err}");
}

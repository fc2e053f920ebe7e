//! `vpt can decode | dump` and encode's value names, start values and refusals, as a vehicle
//! engineer used to cantools and can-utils runs them (the README's CAN examples are here).

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

const PRIUS: &str = "../testdata/can/toyota_prius_2010_pt.dbc";
const NODSU: &str = "../testdata/can/toyota_nodsu_pt.dbc";
const PARK_DBC: &str = "frames/park_steering.dbc";
const PARK_RON: &str = "frames/park_steering.ron";

/// Runs vpt with `stdin` as its standard input: (exit code, stdout, stderr).
fn vpt_in(args: &[&str], stdin: &str) -> (Option<i32>, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_vpt"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("vpt runs");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(stdin.as_bytes())
        .expect("stdin written");
    let out = child.wait_with_output().expect("vpt ends");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn vpt(args: &[&str]) -> (Option<i32>, String, String) {
    vpt_in(args, "")
}

/// A file in a fresh folder of the test's own.
fn temp_file(test: &str, name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vpt-can-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("temp file");
    path
}

#[test]
fn decode_finds_the_message_by_identifier_without_message() {
    // README: vpt can decode --dbc toyota_prius_2010_pt.dbc 2E4#81FA24008D000000
    let (code, out, err) = vpt(&["can", "decode", "--dbc", PRIUS, "2E4#81FA24008D000000"]);
    assert_eq!(code, Some(0), "{err}");
    // The known-good frame of testdata/can: counter 0, torque -1500, checksum 141 (0x8D).
    assert_eq!(
        out,
        "2E4#81FA24008D000000 ::\nSTEERING_LKA(\n    SET_ME_1: 1,\n    COUNTER: 0,\n    \
         STEER_REQUEST: 1,\n    STEER_TORQUE_CMD: -1500,\n    LKA_STATE: 0,\n    CHECKSUM: 141\n)\n"
    );
    // Another message of the same file, found by its identifier 0x127, with a value name.
    let (code, out, _) = vpt(&[
        "can",
        "decode",
        "-s",
        "--dbc",
        PRIUS,
        "127#0000000000300000",
    ]);
    assert_eq!(code, Some(0));
    assert_eq!(
        out,
        "127#0000000000300000 :: GEAR_PACKET(CAR_MOVEMENT: 0, GEAR: D, COUNTER: 0, CHECKSUM: 0)\n"
    );
    // An identifier no message has, given as an argument: refused with the file.
    let (code, _, err) = vpt(&["can", "decode", "--dbc", PRIUS, "2E5#00"]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("toyota_prius_2010_pt.dbc: no message has the standard identifier 2E5"),
        "{err}"
    );
}

/// What `candump -L vcan0`, `candump vcan0` (default) and `candump -t a` print for the same
/// frames, and lines that are not frames of the DBC.
const STREAM: &str = "\
(1436509052.249713) vcan0 2E4#81FA24008D000000
  vcan0  2E4   [8]  83 FF FF 00 6F 00 00 00
 (1436509052.250000)  vcan0  127   [8]  00 00 00 00 00 30 00 00   '.....0..'
interface vcan0 went down
(1436509052.250713) vcan0 000002E4#81FA24008D000000
(1436509052.251713) vcan0 7FF#00
  vcan0  2E4   [4]  81 FA 24 00
";

#[test]
fn decode_reads_candump_output_on_stdin_as_cantools_does() {
    // README: candump -L can0 | vpt can decode -s --dbc toyota_prius_2010_pt.dbc
    let (code, out, err) = vpt_in(&["can", "decode", "-s", "--dbc", PRIUS], STREAM);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 7, "{out}");
    assert_eq!(
        lines[0],
        "(1436509052.249713) vcan0 2E4#81FA24008D000000 :: STEERING_LKA(SET_ME_1: 1, COUNTER: 0, \
         STEER_REQUEST: 1, STEER_TORQUE_CMD: -1500, LKA_STATE: 0, CHECKSUM: 141)"
    );
    assert!(
        lines[1].starts_with("  vcan0  2E4   [8]  83 FF FF 00 6F 00 00 00 :: STEERING_LKA(")
            && lines[1].contains("COUNTER: 1,")
            && lines[1].contains("STEER_TORQUE_CMD: -1,"),
        "{}",
        lines[1]
    );
    assert!(
        lines[2].ends_with(":: GEAR_PACKET(CAR_MOVEMENT: 0, GEAR: D, COUNTER: 0, CHECKSUM: 0)"),
        "{}",
        lines[2]
    );
    // Text, an extended 0x2E4 (not the standard STEERING_LKA) and an unknown id: echoed.
    assert_eq!(lines[3], "interface vcan0 went down");
    assert_eq!(
        lines[4],
        "(1436509052.250713) vcan0 000002E4#81FA24008D000000"
    );
    assert_eq!(lines[5], "(1436509052.251713) vcan0 7FF#00");
    // A frame of a known message with the wrong length: said after its line, and exit 1.
    assert_eq!(
        lines[6],
        "  vcan0  2E4   [4]  81 FA 24 00 :: frame 2E4#81FA2400 is not STEERING_LKA (2E4 standard, 8 bytes)"
    );
    assert_eq!(code, Some(1));
    assert!(err.contains("1 frame(s) did not decode"), "{err}");
}

#[test]
fn decode_reads_candump_log_files_and_locates_a_bad_line() {
    let log = temp_file(
        "log",
        "candump-2026-12-16.log",
        "(1436509052.249713) can0 2E4#81FA24008D000000\n(1436509052.259713) can0 2E4#8905DC0058000000\n",
    );
    let log = log.to_str().expect("utf-8 path");
    let (code, out, err) = vpt(&[
        "can",
        "decode",
        "-s",
        "--dbc",
        PRIUS,
        "--message",
        "STEERING_LKA",
        "--checksum",
        "CHECKSUM=toyota",
        "--log",
        log,
    ]);
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2, "{out}");
    assert!(lines[0].contains("STEER_TORQUE_CMD: -1500,") && lines[0].ends_with(") checksum ok"));
    assert!(
        lines[1].contains("COUNTER: 4,")
            && lines[1].contains("STEER_TORQUE_CMD: 1500,")
            && lines[1].ends_with(") checksum ok"),
        "{}",
        lines[1]
    );
    // A line shaped like a frame but cut short: echoed, located on stderr, exit 1.
    let bad = temp_file(
        "log",
        "cut.log",
        "(1.0) can0 2E4#81FA24008D000000\n(1.1) can0 2E4#81FA2\n",
    );
    let bad = bad.to_str().expect("utf-8 path");
    let (code, out, err) = vpt(&["can", "decode", "--dbc", PRIUS, "--log", bad]);
    assert_eq!(code, Some(1));
    assert!(out.ends_with("(1.1) can0 2E4#81FA2\n"), "{out}");
    assert!(
        err.contains("cut.log:2: '2E4#81FA2' is not ID#DATA: the data is not 0 to 8 bytes"),
        "{err}"
    );
}

#[test]
fn decoded_values_are_printed_at_their_resolution_with_units() {
    // STEERING_LTA's angle has a step of 0.0573 deg: 218 steps are 12.4914, which a float
    // prints as 12.491399999999999.
    let mut args = vec!["can", "encode", "--dbc", NODSU, "--message", "STEERING_LTA"];
    let zeros = [
        "CHECKSUM=0",
        "SETME_X3=0",
        "PERCENTAGE=0",
        "TORQUE_WIND_DOWN=0",
        "ANGLE=0",
        "STEER_REQUEST_2=0",
        "LKA_ACTIVE=0",
        "CLEAR_HOLD_STEERING_ALERT=0",
        "COUNTER=0",
        "STEER_REQUEST=0",
        "SETME_X1=0",
    ];
    args.extend(zeros);
    args.push("STEER_ANGLE_CMD=12.4914");
    let (code, frame, err) = vpt(&args);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(frame.trim(), "191#0000DA0000000000");
    let (_, out, _) = vpt(&["can", "decode", "-s", "--dbc", NODSU, frame.trim()]);
    assert!(out.contains("STEER_ANGLE_CMD: 12.4914,"), "{out}");
    assert!(out.contains("ANGLE: 0.0,"), "{out}");
    // A value name of the same file (VAL_ 401 SETME_X3 ... 0 "TSS 2.0 on Alphard, ...").
    assert!(
        out.contains("SETME_X3: TSS 2.0 on Alphard, Highlander, NX,"),
        "{out}"
    );
    // The park frame's unit, from its DBC and from its RON description alike.
    for source in [["--dbc", PARK_DBC], ["--frame", PARK_RON]] {
        let (code, out, err) = vpt(&[
            "can",
            "decode",
            "-s",
            source[0],
            source[1],
            "--checksum",
            "CHECKSUM=xor",
            "120#7B0001000000057F",
        ]);
        assert_eq!(code, Some(0), "{err}");
        assert_eq!(
            out,
            "120#7B0001000000057F :: PARK_STEERING(STEER_ANGLE_CMD: 12.3 deg, STEER_REQUEST: 1, \
             STOP_REQUEST: drive, COUNTER: 5, CHECKSUM: 127) checksum ok\n"
        );
    }
}

#[test]
fn encode_takes_value_names_and_start_values_and_refuses_what_the_dbc_refuses() {
    // README: the park frame from its DBC and from its RON description.
    let (code, dbc, err) = vpt(&[
        "can",
        "encode",
        "--dbc",
        PARK_DBC,
        "--message",
        "PARK_STEERING",
        "--checksum",
        "CHECKSUM=xor",
        "STEER_ANGLE_CMD=12.3",
        "STOP_REQUEST=drive",
        "COUNTER=5",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let (_, ron, _) = vpt(&[
        "can",
        "encode",
        "--frame",
        PARK_RON,
        "--count",
        "5",
        "STEER_ANGLE_CMD=12.3",
        "STOP_REQUEST=0",
    ]);
    // 123 = 0x7B steps of 0.1 deg; STEER_REQUEST 1 (the DBC's start value, the RON's
    // constant); the XOR of 7B 00 01 00 00 00 05 is 7F.
    assert_eq!(dbc.trim(), "120#7B0001000000057F");
    assert_eq!(ron, dbc);
    // GEAR=D by name is raw 3 in GEAR (47|4 big-endian: byte 5's high nibble).
    let (code, out, err) = vpt(&[
        "can",
        "encode",
        "--dbc",
        PRIUS,
        "--message",
        "GEAR_PACKET",
        "GEAR=D",
        "CAR_MOVEMENT=0",
        "COUNTER=0",
        "CHECKSUM=0",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(out.trim(), "127#0000000000300000");
    let (code, _, err) = vpt(&[
        "can",
        "encode",
        "--dbc",
        PRIUS,
        "--message",
        "GEAR_PACKET",
        "GEAR=Drive",
    ]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains(
            "frame GEAR_PACKET, signal GEAR: 'Drive' is neither a number nor one of its value \
             names: P (0), R (1), N (2), D (3), B (4)"
        ),
        "{err}"
    );
    // Omitted signals without a start value: refused, all named.
    let (code, _, err) = vpt(&[
        "can",
        "encode",
        "--dbc",
        PARK_DBC,
        "--message",
        "PARK_STEERING",
        "STEER_ANGLE_CMD=1",
    ]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains(
            "frame PARK_STEERING: no value for STOP_REQUEST, COUNTER, CHECKSUM: give each"
        ),
        "{err}"
    );
    // The DBC's [min|max]: [-720|720] for the angle.
    let (code, _, err) = vpt(&[
        "can",
        "encode",
        "--dbc",
        PARK_DBC,
        "--message",
        "PARK_STEERING",
        "--checksum",
        "CHECKSUM=xor",
        "STEER_ANGLE_CMD=720.5",
        "STOP_REQUEST=stop",
        "COUNTER=0",
    ]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("signal STEER_ANGLE_CMD: 720.5 is outside the signal's range [-720, 720]"),
        "{err}"
    );
    // encode needs the message; decode does not.
    let (code, _, err) = vpt(&["can", "encode", "--dbc", PARK_DBC, "STOP_REQUEST=1"]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("vpt can encode --dbc needs --message NAME"),
        "{err}"
    );
}

#[test]
fn extended_identifiers_are_kept_apart_from_standard_ones() {
    let dbc = temp_file(
        "ext",
        "ext.dbc",
        "VERSION \"\"\n\nBO_ 2147484388 EXT: 2 X\n SG_ SPEED : 0|16@1+ (0.01,0) [0|0] \"km/h\" X\n\n\
         BO_ 740 STD: 2 X\n SG_ RAW : 0|16@1+ (1,0) [0|0] \"\" X\n",
    );
    let dbc = dbc.to_str().expect("utf-8 path");
    let (code, out, err) = vpt(&[
        "can",
        "decode",
        "-s",
        "--dbc",
        dbc,
        "000002E4#1027",
        "2E4#1027",
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        out,
        "000002E4#1027 :: EXT(SPEED: 100.00 km/h)\n2E4#1027 :: STD(RAW: 10000)\n"
    );
    let (_, out, _) = vpt(&[
        "can",
        "encode",
        "--dbc",
        dbc,
        "--message",
        "EXT",
        "SPEED=100",
    ]);
    assert_eq!(out.trim(), "000002E4#1027");
    // cansend's rule: 3 hex digits standard, 8 extended; anything else is refused.
    let (code, _, err) = vpt(&["can", "decode", "--dbc", dbc, "02E4#1027"]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("3 hex digits (standard) or 8 (extended)"),
        "{err}"
    );
}

#[test]
fn dump_lists_messages_and_signals() {
    // README: vpt can dump controller/frames/park_steering.dbc
    let (code, out, err) = vpt(&["can", "dump", PARK_DBC]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        out,
        "PARK_STEERING: id 0x120 (standard), 8 bytes, line 15
  SIGNAL           START  LENGTH  ORDER          TYPE      SCALE  OFFSET  RANGE        UNIT  START-VALUE  VALUES
  STEER_ANGLE_CMD  0      16      little-endian  signed    0.1    0       [-720, 720]  deg   -
  STEER_REQUEST    16     1       little-endian  unsigned  1      0       [0, 1]       -     1
  STOP_REQUEST     17     1       little-endian  unsigned  1      0       [0, 1]       -     -            0=drive, 1=stop
  COUNTER          48     4       little-endian  unsigned  1      0       [0, 15]      -     -
  CHECKSUM         56     8       little-endian  unsigned  1      0       [0, 255]     -     -
"
    );
    // The RON description: its counter, checksum and constants too.
    let (code, out, _) = vpt(&["can", "dump", PARK_RON]);
    assert_eq!(code, Some(0));
    assert!(
        out.ends_with("  counter COUNTER; checksum CHECKSUM (XOR); constant STEER_REQUEST = 1\n"),
        "{out}"
    );
    // The Prius: 26 messages; a range that contradicts its type is shown as the bits' and noted.
    let (code, out, _) = vpt(&["can", "dump", PRIUS]);
    assert_eq!(code, Some(0));
    assert_eq!(out.matches(" bytes, line ").count(), 26, "{out}");
    assert!(
        out.contains("GEAR_PACKET: id 0x127 (standard), 8 bytes, line "),
        "{out}"
    );
    assert!(out.contains("0=P, 1=R, 2=N, 3=D, 4=B"), "{out}");
    assert!(
        out.contains("bits [-32768, 32767]")
            && out
                .contains("note: signal STEER_TORQUE_CMD: the DBC's range [0|65535] does not fit"),
        "{out}"
    );
    let (code, out, _) = vpt(&["can", "dump", PRIUS, "--message", "GEAR_PACKET"]);
    assert_eq!(code, Some(0));
    assert_eq!(out.matches(" bytes, line ").count(), 1, "{out}");
}

#[test]
fn dbc_problems_are_located() {
    // A syntax error: file, line and column from can-dbc's parser.
    let text = std::fs::read_to_string(PRIUS).expect("DBC");
    let broken: String = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 19 {
                " SG_ BROKEN 12|x@0+ (1,0) [0|1] \"\" XXX\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let path = temp_file("syntax", "broken.dbc", &broken);
    let path = path.to_str().expect("utf-8 path");
    let (code, _, err) = vpt(&["can", "dump", path]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("broken.dbc:20:13: the DBC does not parse: expected ident"),
        "{err}"
    );
    // A message the frame model cannot carry: its BO_ line, and the rest stays usable.
    let dbc = temp_file(
        "mux",
        "mux.dbc",
        "VERSION \"\"\n\nBO_ 100 MUXED: 8 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n SG_ B M : 8|8@1+ (1,0) [0|0] \"\" X\n\
          SG_ C m1 : 16|8@1+ (1,0) [0|0] \"\" X\n\nBO_ 101 PLAIN: 1 X\n SG_ P : 0|8@1+ (1,0) [0|0] \"\" X\n",
    );
    let dbc = dbc.to_str().expect("utf-8 path");
    let (code, out, _) = vpt(&["can", "dump", dbc]);
    assert_eq!(code, Some(0));
    assert!(
        out.contains("MUXED: id 0x064 (standard): not usable: ")
            && out.contains("mux.dbc:3:1: message MUXED: signal B is multiplexed"),
        "{out}"
    );
    // Two messages with one identifier: the second is not usable, and says whose it is.
    let twice = temp_file(
        "twice",
        "twice.dbc",
        "VERSION \"\"\n\nBO_ 288 FIRST: 1 X\n SG_ A : 0|8@1+ (1,0) [0|0] \"\" X\n\n\
         BO_ 288 SECOND: 1 X\n SG_ B : 0|8@1+ (1,0) [0|0] \"\" X\n",
    );
    let twice = twice.to_str().expect("utf-8 path");
    let (code, out, err) = vpt(&["can", "dump", twice]);
    assert_eq!(code, Some(0), "{err}");
    assert!(
        out.contains("SECOND: id 0x120 (standard): not usable: ")
            && out.contains(
                "twice.dbc:6:1: message SECOND: its identifier 0x120 is message FIRST's (line 3)"
            ),
        "{out}"
    );
    let (code, out, err) = vpt(&["can", "decode", "-s", "--dbc", dbc, "065#2A"]);
    assert_eq!(
        (code, out.as_str()),
        (Some(0), "065#2A :: PLAIN(P: 42)\n"),
        "{err}"
    );
    let (code, _, err) = vpt(&["can", "decode", "--dbc", dbc, "064#0000000000000000"]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("mux.dbc:3:1: message MUXED: signal B is multiplexed"),
        "{err}"
    );
}

/// The values of one decoded single-line output, split by the signal names in order.
fn fields(line: &str, names: &[&str]) -> Vec<String> {
    let body = line
        .split_once(" :: ")
        .and_then(|(_, b)| b.split_once('('))
        .map(|(_, b)| b.trim_end().trim_end_matches(')'))
        .unwrap_or_else(|| panic!("not a decoded line: {line}"));
    let mut out = Vec::new();
    let mut rest = body;
    for (k, name) in names.iter().enumerate() {
        rest = rest
            .strip_prefix(&format!("{name}: "))
            .unwrap_or_else(|| panic!("{name} expected in {body}"));
        let end = match names.get(k + 1) {
            Some(next) => rest
                .find(&format!(", {next}: "))
                .unwrap_or_else(|| panic!("{next} expected in {body}")),
            None => rest.len(),
        };
        out.push(rest[..end].to_string());
        rest = rest[end..].trim_start_matches(", ");
    }
    out
}

#[test]
fn decode_agrees_with_cantools_where_it_is_installed() {
    use controller::can::dbc::Database;
    let python = Command::new("python3")
        .args(["-c", "import cantools"])
        .output();
    if !python.is_ok_and(|o| o.status.success()) {
        eprintln!("skipped: the Python package cantools is not installed (pip install cantools)");
        return;
    }
    let mut compared = 0;
    for file in [PRIUS, NODSU] {
        let db = Database::from_file(std::path::Path::new(file)).expect("DBC");
        // 16 frames of pseudo-random bytes for every message, as candump -L writes them.
        let mut seed: u64 = 0x5EED_CA4D;
        let mut lines = String::new();
        let mut specs = Vec::new();
        for m in &db.messages {
            let Ok(spec) = &m.spec else { continue };
            for _ in 0..16 {
                let data: Vec<u8> = (0..spec.dlc)
                    .map(|_| {
                        seed = seed
                            .wrapping_mul(6_364_136_223_846_793_005)
                            .wrapping_add(1_442_695_040_888_963_407);
                        (seed >> 33) as u8
                    })
                    .collect();
                let frame = controller::can::CanFrame {
                    id: spec.id,
                    extended: spec.extended,
                    data,
                };
                lines.push_str(&format!("(1.000000) can0 {frame}\n"));
                specs.push(spec.clone());
            }
        }
        let (code, ours, err) = vpt_in(&["can", "decode", "-s", "--dbc", file], &lines);
        assert_eq!(code, Some(0), "{err}");
        let mut child = Command::new("python3")
            .args(["-m", "cantools", "decode", "-s", file])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .expect("cantools runs");
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(lines.as_bytes())
            .expect("written");
        let theirs = child.wait_with_output().expect("cantools ends");
        let theirs = String::from_utf8_lossy(&theirs.stdout).into_owned();
        for ((a, b), spec) in ours.lines().zip(theirs.lines()).zip(&specs) {
            let names: Vec<&str> = spec.signals.iter().map(|s| s.name.as_str()).collect();
            let (fa, fb) = (fields(a, &names), fields(b, &names));
            for ((va, vb), s) in fa.iter().zip(&fb).zip(&spec.signals) {
                let number = |v: &str| v.split(' ').next().and_then(|n| n.parse::<f64>().ok());
                match (number(va), number(vb)) {
                    (Some(x), Some(y)) => {
                        // Ours is rounded to the signal's resolution, theirs is the float.
                        let tolerance = 0.5 * 10f64.powi(-(s.decimals() as i32)) + 1e-9;
                        assert!(
                            (x - y).abs() <= tolerance,
                            "{}: {va} vs cantools {vb}\n{a}\n{b}",
                            s.name
                        );
                        assert_eq!(
                            va.split_once(' ').map(|u| u.1),
                            vb.split_once(' ').map(|u| u.1),
                            "unit"
                        );
                    }
                    _ => assert_eq!(va, vb, "{}: value names\n{a}\n{b}", s.name),
                }
                compared += 1;
            }
        }
        assert_eq!(ours.lines().count(), theirs.lines().count());
        assert_eq!(ours.lines().count(), specs.len());
    }
    eprintln!("{compared} signal values agree with cantools");
    assert!(compared > 1000, "{compared}");
}

#[test]
fn the_readme_decode_examples_print_what_the_readme_shows() {
    // The lines the README shows, candump's -L and default formats, each followed by its
    // decoding: what vpt reads is each line up to " :: ".
    let shown = "\
(1436509052.249713) can0 2E4#81FA24008D000000 :: STEERING_LKA(SET_ME_1: 1, COUNTER: 0, STEER_REQUEST: 1, STEER_TORQUE_CMD: -1500, LKA_STATE: 0, CHECKSUM: 141)
  can0  127   [8]  00 00 00 00 00 30 00 00 :: GEAR_PACKET(CAR_MOVEMENT: 0, GEAR: D, COUNTER: 0, CHECKSUM: 0)
";
    let input: String = shown
        .lines()
        .map(|l| format!("{}\n", l.split(" :: ").next().expect("line")))
        .collect();
    let (code, out, err) = vpt_in(&["can", "decode", "-s", "--dbc", PRIUS], &input);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(out, shown);
    // vpt can decode -s --dbc controller/frames/park_steering.dbc --checksum CHECKSUM=xor
    //     --log candump-2026-12-16.log, on a log that vpt run's CandumpLog writes.
    let log = temp_file(
        "readme",
        "candump-2026-12-16.log",
        "(1765872000.000000) can0 120#7B0001000000057F\n(1765872000.050000) can0 120#0000030000000605\n",
    );
    let (code, out, err) = vpt(&[
        "can",
        "decode",
        "-s",
        "--dbc",
        PARK_DBC,
        "--checksum",
        "CHECKSUM=xor",
        "--log",
        log.to_str().expect("utf-8 path"),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert_eq!(
        out,
        "(1765872000.000000) can0 120#7B0001000000057F :: PARK_STEERING(STEER_ANGLE_CMD: 12.3 deg, \
         STEER_REQUEST: 1, STOP_REQUEST: drive, COUNTER: 5, CHECKSUM: 127) checksum ok\n\
         (1765872000.050000) can0 120#0000030000000605 :: PARK_STEERING(STEER_ANGLE_CMD: 0.0 deg, \
         STEER_REQUEST: 1, STOP_REQUEST: stop, COUNTER: 6, CHECKSUM: 5) checksum ok\n"
    );
}

//! The protocol's messages: the handshake, one observation per tick, and the client's replies.

use serde::{Deserialize, Serialize};

use crate::config::setup::Setup;
use crate::control::command_source::TickInput;
use crate::control::user::JointCommand;

/// The protocol's version, in [`Hello`].
pub const PROTOCOL: u32 = 1;

/// The first message: what the client controls and at which rates.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Hello {
    /// Always `"hello"`.
    #[serde(rename = "type")]
    pub kind: String,
    /// [`PROTOCOL`].
    pub protocol: u32,
    /// MuJoCo's nq and nv of the robot's model (nv = 6 + n).
    pub nq: usize,
    /// See `nq`.
    pub nv: usize,
    /// The joints in command order (n).
    pub joints: Vec<String>,
    /// Their lower limits [rad].
    pub lower: Vec<f64>,
    /// Their upper limits [rad].
    pub upper: Vec<f64>,
    /// The joint speed limit floatsim's own stack keeps [rad/s].
    pub max_joint_velocity: f64,
    /// Physics steps per second.
    pub physics_rate: f64,
    /// Control ticks (messages) per second.
    pub control_rate: f64,
    /// Camera frames per second.
    pub camera_rate: f64,
    /// Simulated time of the run [s].
    pub duration: f64,
    /// Camera image width [px].
    pub image_width: usize,
    /// Camera image height [px].
    pub image_height: usize,
    /// The desired features `s_d`, u0 v0 … u3 v3 [px].
    pub desired_px: Vec<f64>,
    /// The joints' initial positions [rad].
    pub q: Vec<f64>,
}

impl Hello {
    /// The handshake of a run set up as `setup`.
    pub fn of(setup: &Setup) -> Self {
        let hinges = &setup.robot.hinges;
        let q0 = setup.physics.qpos();
        let s = &setup.scenario;
        Hello {
            kind: "hello".into(),
            protocol: PROTOCOL,
            nq: setup.physics_model.nq(),
            nv: setup.physics_model.nv(),
            joints: hinges.iter().map(|h| h.name.clone()).collect(),
            lower: hinges.iter().map(|h| h.range.0).collect(),
            upper: hinges.iter().map(|h| h.range.1).collect(),
            max_joint_velocity: s.max_joint_velocity,
            physics_rate: setup.clock.physics_hz as f64,
            control_rate: s.control_rate,
            camera_rate: s.camera_rate,
            duration: s.duration,
            image_width: setup.camera.width,
            image_height: setup.camera.height,
            desired_px: setup
                .goal
                .desired_px
                .iter()
                .flat_map(|p| [p.u, p.v])
                .collect(),
            q: hinges.iter().map(|h| q0[h.qpos]).collect(),
        }
    }
}

/// The client's answer to [`Hello`].
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct HelloReply {
    /// Whether it wants the camera frames.
    pub images: bool,
}

/// One control tick's observation, as a line into `out` (cleared first): `image_bytes` is
/// announced when `image` is given (its bytes follow the line; the caller writes them).
pub fn write_tick(
    out: &mut Vec<u8>,
    tick: u64,
    input: &TickInput<'_>,
    image: Option<(usize, f64)>,
) {
    #[derive(Serialize)]
    struct Tick<'a> {
        #[serde(rename = "type")]
        kind: &'static str,
        tick: u64,
        t: f64,
        q: &'a [f64],
        qdot: &'a [f64],
        features_px: Option<[f64; 8]>,
        desired_px: [f64; 8],
        #[serde(skip_serializing_if = "Option::is_none")]
        image_bytes: Option<usize>,
        #[serde(skip_serializing_if = "Option::is_none")]
        image_t: Option<f64>,
    }
    let px = |p: &[crate::vision::pixel::PixelPoint; 4]| -> [f64; 8] {
        std::array::from_fn(|i| if i % 2 == 0 { p[i / 2].u } else { p[i / 2].v })
    };
    out.clear();
    let message = Tick {
        kind: "tick",
        tick,
        t: input.t,
        q: input.q,
        qdot: input.qdot,
        features_px: input.features_px.as_ref().map(px),
        desired_px: px(input.desired_px),
        image_bytes: image.map(|i| i.0),
        image_t: image.map(|i| i.1),
    };
    serde_json::to_writer(&mut *out, &message).expect("numbers and strings serialize");
    out.push(b'\n');
}

/// The last message: the run is over at `t`.
pub fn end(t: f64) -> Vec<u8> {
    format!("{}\n", serde_json::json!({"type": "end", "t": t})).into_bytes()
}

/// A client's reply: the command of its tick. The numbers are kept as written and read by
/// Rust's exact parser, so that a client's doubles arrive bit for bit whatever digits it prints.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Reply<'a> {
    #[serde(borrow)]
    qdot: Option<Vec<&'a serde_json::value::RawValue>>,
    #[serde(borrow)]
    q: Option<Vec<&'a serde_json::value::RawValue>>,
}

/// The numbers of `key`'s array.
fn numbers(key: &str, raw: &[&serde_json::value::RawValue]) -> Result<Vec<f64>, String> {
    raw.iter()
        .enumerate()
        .map(|(k, v)| {
            v.get()
                .parse::<f64>()
                .map_err(|_| format!("entry {k} of \"{key}\" is not a number: {}", v.get()))
        })
        .collect()
}

/// What a reply line commands, or why it is not a command.
pub fn parse_reply(line: &str) -> Result<JointCommand, String> {
    if let Some(command) = plain_reply(line.as_bytes()) {
        return Ok(command);
    }
    let reply: Reply = serde_json::from_str(line).map_err(|e| e.to_string())?;
    match (reply.qdot, reply.q) {
        (Some(v), None) => Ok(JointCommand::Velocity(numbers("qdot", &v)?)),
        (None, Some(q)) => Ok(JointCommand::Position(numbers("q", &q)?)),
        (Some(_), Some(_)) => Err("both \"qdot\" and \"q\": a command is one of them".into()),
        (None, None) => Err("neither \"qdot\" nor \"q\"".into()),
    }
}

/// The command of a reply in its plain form, `{"qdot":[…]}` or `{"q":[…]}` with JSON numbers
/// and any JSON whitespace, read without serde (a third of the round trip's own work went
/// to serde's parse); None for anything else, which [`parse_reply`] then reads with serde
/// (the same command, or the error). Each number is read by the same exact parser.
fn plain_reply(line: &[u8]) -> Option<JointCommand> {
    let mut rest = skip_space(line).strip_prefix(b"{")?;
    rest = skip_space(rest);
    let (velocity, after) = if let Some(r) = rest.strip_prefix(b"\"qdot\"") {
        (true, r)
    } else {
        (false, rest.strip_prefix(b"\"q\"")?)
    };
    rest = skip_space(skip_space(after).strip_prefix(b":")?);
    rest = skip_space(rest.strip_prefix(b"[")?);
    let mut values = Vec::with_capacity(64);
    if let Some(r) = rest.strip_prefix(b"]") {
        rest = r;
    } else {
        loop {
            let end = rest
                .iter()
                .position(|&b| matches!(b, b',' | b']' | b' ' | b'\t' | b'\n' | b'\r'))?;
            let number = &rest[..end];
            if !is_json_number(number) {
                return None;
            }
            // A JSON number is ASCII, so this is a str.
            values.push(std::str::from_utf8(number).ok()?.parse::<f64>().ok()?);
            rest = skip_space(&rest[end..]);
            match rest.split_first()? {
                (b',', r) => rest = skip_space(r),
                (b']', r) => {
                    rest = r;
                    break;
                }
                _ => return None,
            }
        }
    }
    let rest = skip_space(skip_space(rest).strip_prefix(b"}")?);
    if !rest.is_empty() {
        return None;
    }
    Some(if velocity {
        JointCommand::Velocity(values)
    } else {
        JointCommand::Position(values)
    })
}

/// `bytes` after its leading JSON whitespace.
fn skip_space(bytes: &[u8]) -> &[u8] {
    let start = bytes
        .iter()
        .position(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r'))
        .unwrap_or(bytes.len());
    &bytes[start..]
}

/// Whether `token` is a number by JSON's grammar: `-?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?`
/// (Rust's parser also takes `inf`, `+1`, `.5` and `1.`, which JSON does not).
fn is_json_number(token: &[u8]) -> bool {
    let digits = |t: &[u8]| t.iter().take_while(|b| b.is_ascii_digit()).count();
    let mut t = token.strip_prefix(b"-").unwrap_or(token);
    match digits(t) {
        0 => return false,
        n if n > 1 && t[0] == b'0' => return false,
        n => t = &t[n..],
    }
    if let Some(r) = t.strip_prefix(b".") {
        match digits(r) {
            0 => return false,
            n => t = &r[n..],
        }
    }
    if let Some(r) = t.strip_prefix(b"e").or_else(|| t.strip_prefix(b"E")) {
        let r = r
            .strip_prefix(b"+")
            .or_else(|| r.strip_prefix(b"-"))
            .unwrap_or(r);
        match digits(r) {
            0 => return false,
            n => t = &r[n..],
        }
    }
    t.is_empty()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replies_are_velocities_or_positions_and_nothing_else() {
        assert_eq!(
            parse_reply(r#"{"qdot":[1,2.5]}"#),
            Ok(JointCommand::Velocity(vec![1.0, 2.5]))
        );
        assert_eq!(
            parse_reply(r#"{"q":[0.25]}"#),
            Ok(JointCommand::Position(vec![0.25]))
        );
        assert!(parse_reply(r#"{"qdot":[1],"q":[1]}"#)
            .unwrap_err()
            .contains("both"));
        assert!(parse_reply(r#"{}"#).unwrap_err().contains("neither"));
        assert!(parse_reply(r#"{"qd":[1]}"#)
            .unwrap_err()
            .contains("unknown field `qd`"));
        assert!(parse_reply("hello").is_err());
        assert!(parse_reply(r#"{"qdot":[1,null]}"#)
            .unwrap_err()
            .contains("entry 1 of \"qdot\" is not a number: null"));
        // The digits a client prints arrive as the double they denote (17 digits or shortest).
        assert_eq!(
            parse_reply(r#"{"qdot":[0.30000000000000004, 2.2250738585072014e-308]}"#),
            Ok(JointCommand::Velocity(vec![0.1 + 0.2, f64::MIN_POSITIVE]))
        );
    }

    /// What serde alone reads from `line` (the path before the plain form was read by hand).
    fn by_serde(line: &str) -> Result<JointCommand, String> {
        let reply: Reply = serde_json::from_str(line).map_err(|e| e.to_string())?;
        match (reply.qdot, reply.q) {
            (Some(v), None) => Ok(JointCommand::Velocity(numbers("qdot", &v)?)),
            (None, Some(q)) => Ok(JointCommand::Position(numbers("q", &q)?)),
            _ => Err("not one command".into()),
        }
    }

    #[test]
    fn the_plain_form_is_read_as_serde_reads_it() {
        let plain = [
            r#"{"qdot":[0,0,0]}"#,
            r#"{"qdot":[]}"#,
            r#"{ "q" : [ -0.0 , 1e-3,2E+2, 0.30000000000000004 ] } "#,
            "{\"qdot\":[1.5,\t-2.25e-308]}\r",
            r#"{"qdot":[1e400,-1e400,123456789012345678901234567890]}"#,
        ];
        for line in plain {
            let hand = plain_reply(line.as_bytes());
            assert!(hand.is_some(), "{line} is plain");
            let (hand, serde) = (hand.map(|c| format!("{c:?}")), by_serde(line));
            assert_eq!(hand, serde.map(|c| format!("{c:?}")).ok(), "{line}");
        }
        // Not JSON numbers, or not the plain form: left to serde, which says why.
        let other = [
            r#"{"qdot":[inf]}"#,
            r#"{"qdot":[+1]}"#,
            r#"{"qdot":[.5]}"#,
            r#"{"qdot":[1.]}"#,
            r#"{"qdot":[01]}"#,
            r#"{"qdot":[1e]}"#,
            r#"{"qdot":[-]}"#,
            r#"{"qdot":[NaN]}"#,
            r#"{"qdot":[1,]}"#,
            r#"{"qdot":[1 2]}"#,
            r#"{"qdot":[1],"q":[1]}"#,
            r#"{"qdot":[1]}x"#,
            r#"{"qdot":[1]"#,
            r#"{"\u0071":[1]}"#,
            r#"{"qd":[1]}"#,
        ];
        for line in other {
            assert_eq!(
                plain_reply(line.as_bytes()),
                None,
                "{line} is left to serde"
            );
        }
        assert_eq!(
            parse_reply(r#"{"\u0071":[0.5]}"#),
            Ok(JointCommand::Position(vec![0.5]))
        );
        assert!(parse_reply(r#"{"qdot":[1,]}"#).is_err());
    }
}

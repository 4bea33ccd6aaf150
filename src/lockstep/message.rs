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
    let reply: Reply = serde_json::from_str(line).map_err(|e| e.to_string())?;
    match (reply.qdot, reply.q) {
        (Some(v), None) => Ok(JointCommand::Velocity(numbers("qdot", &v)?)),
        (None, Some(q)) => Ok(JointCommand::Position(numbers("q", &q)?)),
        (Some(_), Some(_)) => Err("both \"qdot\" and \"q\": a command is one of them".into()),
        (None, None) => Err("neither \"qdot\" nor \"q\"".into()),
    }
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
}

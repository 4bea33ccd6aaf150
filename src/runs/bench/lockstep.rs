//! The protocol's own cost: an echo client (`floatsim lockstep-echo`, which answers every
//! observation at once with zero joint velocities) and the round trip of one tick's message.

use std::io::{BufRead, Write};

use crate::config::setup::Setup;
use crate::control::command_source::{TickInput, TickRecord};
use crate::control::context::Observation;
use crate::control::user::CommandClient;
use crate::lockstep::Hello;
use crate::lockstep::{LockstepClient, LockstepError};
use crate::runs::bench::{time, Stats};

/// The echo client: reads the handshake and the ticks from standard input, answers each tick
/// with n zero joint velocities, and returns at the end message or the end of the input.
///
/// It parses the handshake (for n) but not the observations: a tick is known by its line's
/// start (`{"type":"tick"`, the order floatsim writes), read whole and answered at once. So
/// the bench times the protocol (floatsim's writing and parsing, the pipes, the wake-ups),
/// not a JSON parser in the client; a client's own parse of an observation is its work.
pub fn echo() -> std::io::Result<()> {
    let mut stdin = std::io::stdin().lock();
    // Stdout's LineWriter writes each reply line in one call.
    let mut out = std::io::stdout().lock();
    let invalid = |why: String| std::io::Error::new(std::io::ErrorKind::InvalidData, why);
    let mut zeros = Vec::new();
    let mut line = Vec::new();
    loop {
        line.clear();
        if stdin.read_until(b'\n', &mut line)? == 0 {
            return Ok(());
        }
        if line.starts_with(b"{\"type\":\"tick\"") {
            if zeros.is_empty() {
                return Err(invalid("a tick before the handshake".into()));
            }
            out.write_all(&zeros)?;
        } else if line.starts_with(b"{\"type\":\"hello\"") {
            let hello: Hello = serde_json::from_slice(&line).map_err(|e| invalid(e.to_string()))?;
            zeros = format!(
                "{{\"qdot\":[{}]}}\n",
                vec!["0"; hello.joints.len()].join(",")
            )
            .into_bytes();
            out.write_all(b"{\"images\":false}\n")?;
        } else {
            return Ok(());
        }
    }
}

/// The round trip of one tick's message of the default run's first tick (observation out,
/// command in) with the echo client `exe lockstep-echo`, `samples` times.
pub fn round_trip(
    exe: &std::path::Path,
    setup: &Setup,
    samples: usize,
) -> Result<Stats, LockstepError> {
    let command = format!(
        "'{}' lockstep-echo",
        exe.display().to_string().replace('\'', "'\\''")
    );
    let mut client = LockstepClient::start(&command, &Hello::of(setup), 10.0)?;
    let q: Vec<f64> = setup
        .robot
        .hinges
        .iter()
        .map(|h| setup.physics.qpos()[h.qpos])
        .collect();
    let qdot = vec![0.0; q.len()];
    let observation = Observation::default();
    let input = TickInput {
        t: 0.0,
        q: &q,
        qdot: &qdot,
        features_px: Some(setup.goal.desired_px),
        desired_px: &setup.goal.desired_px,
        frame: None,
        observation: &observation,
    };
    let mut record = TickRecord {
        status: vec!["external"],
        task_error: vec![f64::NAN],
        commanded_momentum: f64::NAN,
        momentum_residual: f64::NAN,
    };
    let mut failed = None;
    let stats = time(samples, || {
        if let Err(e) = client.command(&input, &mut record) {
            failed.get_or_insert(e.to_string());
        }
    });
    client.finish();
    match failed {
        Some(message) => Err(LockstepError::Handshake { command, message }),
        None => Ok(stats),
    }
}

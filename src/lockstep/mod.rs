//! The lockstep protocol: a user's controller in any language, as a process that exchanges one
//! message per control tick with floatsim over its standard input and output.
//!
//! Framing (protocol 1): every message is one JSON object on one line (UTF-8, `\n`-terminated).
//! 1. floatsim writes [`Hello`]: the model's sizes, the joints with their limits, the rates, the
//!    image size and the desired features. The client answers one line, `{"images": false}` or
//!    `{"images": true}` (whether it wants the camera frames), within 10 s or the tick deadline,
//!    whichever is longer.
//! 2. Every control tick floatsim writes an observation ([`message::write_tick`]):
//!    `{"type":"tick","tick":k,"t":…,"q":[n],"qdot":[n],"features_px":[8] or null,"desired_px":[8]}`.
//!    A client that asked for images also gets, with the first tick after each new camera
//!    frame, `"image_bytes":N,"image_t":…` in that line and then exactly N raw bytes (RGB,
//!    row-major from the top row, width × height × 3) after its newline.
//! 3. The client answers one line within the deadline: `{"qdot":[…]}` (n joint velocities
//!    [rad/s], the base twist following from the momentum the robot started with; or nv with
//!    the base twist first) or `{"q":[…]}` (n joint positions [rad]).
//! 4. At the end floatsim writes `{"type":"end","t":…}` and closes the client's standard input;
//!    the client exits (it is stopped after the deadline).
//!
//! Numbers are written in their shortest form that reads back exactly (so a client that reads
//! them into doubles sees floatsim's values bit for bit). The client's standard error is
//! floatsim's. A client that exits, stalls past the deadline, or answers something else ends
//! the run (status 1) with the reason and the line it sent.

pub mod message;
pub mod process;
pub mod reply_reader;

pub use message::Hello;
pub use process::{LockstepClient, LockstepError};

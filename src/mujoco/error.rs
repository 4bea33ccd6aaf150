//! MujocoError, and the routing of MuJoCo's global error and warning handlers.

use std::cell::RefCell;
use std::ffi::CStr;
use std::os::raw::c_char;
use std::path::PathBuf;
use std::sync::OnceLock;

use super::sys;

/// Everything that can go wrong in the MuJoCo layer.
#[derive(Debug, thiserror::Error)]
pub enum MujocoError {
    /// The library found at run time is not the version the bindings were generated for.
    #[error("MuJoCo library version {library} does not match the headers floatsim was built with ({header}); reinstall libmujoco-dev and rebuild")]
    VersionMismatch {
        /// `mj_version()` of the loaded library.
        library: i32,
        /// `mjVERSION_HEADER` of the headers.
        header: i32,
    },
    /// A model file could not be read.
    #[error("cannot read model file '{path}': {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// MuJoCo's parser or compiler refused the model; `message` is MuJoCo's own text (it names the element and line).
    #[error("MuJoCo could not load '{file}': {message}")]
    Load {
        /// The file (or virtual file) that was loaded.
        file: String,
        /// MuJoCo's error buffer.
        message: String,
    },
    /// A name that is not in the model; lists the names that are.
    #[error("{kind} '{name}' not found in the model; {}: [{}]", plural(kind), valid.join(", "))]
    UnknownName {
        /// "body", "joint", "site", "camera", ...
        kind: &'static str,
        /// The name asked for.
        name: String,
        /// Every name of that kind in the model.
        valid: Vec<String>,
    },
    /// An id out of range for the model.
    #[error("{kind} id {id} is out of range (the model has {count})")]
    BadId {
        /// "body", "joint", ...
        kind: &'static str,
        /// The id.
        id: usize,
        /// How many there are.
        count: usize,
    },
    /// A slice passed to a MuJoCo call has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length the model needs.
        expected: usize,
    },
    /// A value MuJoCo would not take.
    #[error("{what} = {value} is invalid; valid: {valid}")]
    Value {
        /// Which value, e.g. "gap of geom 'foot'".
        what: String,
        /// The value given.
        value: String,
        /// What would be valid.
        valid: &'static str,
    },
    /// The offscreen renderer could not be created or used.
    #[error("offscreen rendering: {0}")]
    Render(String),
}

/// The plural users read: "bodies", "joints", "cameras".
fn plural(kind: &str) -> String {
    match kind.strip_suffix('y') {
        Some(stem) if !stem.ends_with(['a', 'e', 'o', 'u']) => format!("{stem}ies"),
        _ => format!("{kind}s"),
    }
}

thread_local! {
    /// Warnings MuJoCo reported on this thread since the last `take_warnings`.
    static WARNINGS: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

/// Returns (and clears) the warning texts MuJoCo printed on this thread.
pub fn take_warnings() -> Vec<String> {
    WARNINGS.with(|w| std::mem::take(&mut *w.borrow_mut()))
}

fn message(msg: *const c_char) -> String {
    if msg.is_null() {
        return String::from("(no message)");
    }
    // SAFETY: MuJoCo passes a NUL-terminated string that lives for the duration of the call.
    unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned()
}

extern "C" fn on_warning(msg: *const c_char) {
    let text = message(msg);
    // Never unwind or block inside a C callback: try_with ignores a torn-down thread-local.
    let _ = WARNINGS.try_with(|w| {
        if let Ok(mut w) = w.try_borrow_mut() {
            w.push(text);
        }
    });
}

extern "C" fn on_error(msg: *const c_char) {
    // MuJoCo's fatal errors cannot be recovered from (its state is undefined after one), and
    // unwinding through C is not allowed; every user input is validated before it reaches C,
    // so reaching this is a floatsim bug: say so clearly instead of MuJoCo's bare exit.
    eprintln!(
        "floatsim: MuJoCo fatal error: {}\n(this is a bug in floatsim: inputs should have been checked before reaching MuJoCo)",
        message(msg)
    );
    std::process::exit(70);
}

static VERSION: OnceLock<Result<(), (i32, i32)>> = OnceLock::new();

/// Checks `mj_version()` against the headers and installs the handlers; idempotent.
pub(crate) fn init() -> Result<(), MujocoError> {
    let checked = VERSION.get_or_init(|| {
        // SAFETY: mj_version has no preconditions. The handler pointers are plain globals of
        // MuJoCo 2.2, written once here (OnceLock) before any other MuJoCo call of this process.
        unsafe {
            sys::mju_user_error = Some(on_error);
            sys::mju_user_warning = Some(on_warning);
            let library = sys::mj_version();
            let header = sys::mjVERSION_HEADER as i32;
            if library == header {
                Ok(())
            } else {
                Err((library, header))
            }
        }
    });
    checked.map_err(|(library, header)| MujocoError::VersionMismatch { library, header })
}

/// MuJoCo's version as `major.minor.patch` (the header's, which [`init`] checks the library
/// against), e.g. `2.2.2`.
pub fn version() -> String {
    let v = sys::mjVERSION_HEADER as i32;
    format!("{}.{}.{}", v / 100, (v / 10) % 10, v % 10)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_value_names_itself_and_what_is_valid() {
        let e = MujocoError::Value {
            what: "gap of geom 'foot'".into(),
            value: "-1".into(),
            valid: "a finite distance ≥ 0 [m]",
        };
        assert_eq!(
            e.to_string(),
            "gap of geom 'foot' = -1 is invalid; valid: a finite distance ≥ 0 [m]"
        );
    }

    #[test]
    fn unknown_names_list_the_valid_ones_under_a_plural() {
        let err = |kind| MujocoError::UnknownName {
            kind,
            name: "x".into(),
            valid: vec!["a".into(), "b".into()],
        };
        assert_eq!(
            err("body").to_string(),
            "body 'x' not found in the model; bodies: [a, b]"
        );
        assert_eq!(
            err("keyframe").to_string(),
            "keyframe 'x' not found in the model; keyframes: [a, b]"
        );
    }
}

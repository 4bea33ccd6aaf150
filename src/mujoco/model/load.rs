//! Loading a Model: from an MJCF file, from in-memory files (MuJoCo's VFS), from URDF text.

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int};
use std::path::Path;
use std::ptr::NonNull;
use std::sync::Mutex;

use super::Model;
use crate::mujoco::error::{init, MujocoError};
use crate::mujoco::sys;

/// MuJoCo's parser and compiler keep global state; one load at a time.
static LOAD_LOCK: Mutex<()> = Mutex::new(());

/// The message MuJoCo wrote into a zeroed error buffer of a load or a save.
fn error_text(error: &[c_char]) -> String {
    // SAFETY: the buffer was zeroed and MuJoCo writes at most its length − 1 characters, so it
    // is NUL-terminated whether MuJoCo wrote a message or not.
    unsafe { CStr::from_ptr(error.as_ptr()) }
        .to_string_lossy()
        .trim()
        .to_string()
}

/// A heap-allocated `mjVFS` (it is ~2 MB, too large for the stack), freed on drop.
struct Vfs(Box<sys::mjVFS>);

impl Vfs {
    fn new() -> Self {
        // SAFETY: mjVFS is plain old data (ints, chars, pointers); all-zero is a valid value,
        // and mj_defaultVFS then initialises it as MuJoCo expects.
        let mut vfs: Box<sys::mjVFS> = unsafe { Box::new_zeroed().assume_init() };
        // SAFETY: vfs points to a live mjVFS.
        unsafe { sys::mj_defaultVFS(vfs.as_mut()) };
        Vfs(vfs)
    }

    fn add(&mut self, name: &str, contents: &[u8]) -> Result<(), MujocoError> {
        let cname = CString::new(name).map_err(|_| MujocoError::Load {
            file: name.to_string(),
            message: "file name contains a NUL byte".into(),
        })?;
        let size = c_int::try_from(contents.len()).map_err(|_| MujocoError::Load {
            file: name.to_string(),
            message: "file too large for MuJoCo's virtual file system".into(),
        })?;
        // SAFETY: cname is NUL-terminated; MuJoCo allocates `size` bytes for the new file.
        let rc = unsafe { sys::mj_makeEmptyFileVFS(self.0.as_mut(), cname.as_ptr(), size) };
        if rc != 0 {
            return Err(MujocoError::Load {
                file: name.to_string(),
                message: format!("cannot add to MuJoCo's virtual file system (code {rc}: 1 = full, 2 = duplicate name)"),
            });
        }
        let slot = (self.0.nfile - 1) as usize;
        // SAFETY: mj_makeEmptyFileVFS just allocated filedata[slot] with exactly `size` bytes.
        unsafe {
            std::ptr::copy_nonoverlapping(
                contents.as_ptr(),
                self.0.filedata[slot] as *mut u8,
                contents.len(),
            )
        };
        Ok(())
    }
}

impl Drop for Vfs {
    fn drop(&mut self) {
        // SAFETY: frees the buffers mj_makeEmptyFileVFS allocated; the box itself is Rust's.
        unsafe { sys::mj_deleteVFS(self.0.as_mut()) }
    }
}

impl Model {
    /// Loads an MJCF file from disk; `<include>`s resolve relative to its directory.
    pub fn from_xml_file(path: &Path) -> Result<Model, MujocoError> {
        // Read it ourselves first so a missing or unreadable file gets the OS's reason.
        let metadata = std::fs::metadata(path).map_err(|source| MujocoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        if metadata.is_dir() {
            // Opening a directory succeeds on Linux; MuJoCo would then say "FILE_READ_ERROR".
            return Err(MujocoError::Io {
                path: path.to_path_buf(),
                source: std::io::ErrorKind::IsADirectory.into(),
            });
        }
        std::fs::File::open(path).map_err(|source| MujocoError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let cpath =
            CString::new(path.to_string_lossy().as_bytes()).map_err(|_| MujocoError::Load {
                file: path.display().to_string(),
                message: "path contains a NUL byte".into(),
            })?;
        Self::load(&cpath, None, &path.display().to_string())
    }

    /// Loads a model from in-memory files (MuJoCo's VFS): `main` names the file to load among
    /// `files` (name, contents); its `<include file=...>`s resolve to the other files by name.
    pub fn from_memory(main: &str, files: &[(&str, &str)]) -> Result<Model, MujocoError> {
        let mut vfs = Vfs::new();
        for (name, contents) in files {
            vfs.add(name, contents.as_bytes())?;
        }
        let cmain = CString::new(main).map_err(|_| MujocoError::Load {
            file: main.to_string(),
            message: "file name contains a NUL byte".into(),
        })?;
        Self::load(&cmain, Some(&vfs), main)
    }

    /// URDF text as MJCF text, through MuJoCo's own URDF import (`mj_loadXML` from the VFS,
    /// then `mj_saveLastXML` of what it parsed); `shown` names the file in errors. `assets`
    /// (name, bytes) go into the same VFS: the meshes, under the names the URDF gives them.
    pub fn urdf_to_mjcf(
        urdf: &str,
        assets: &[(&str, &[u8])],
        shown: &str,
    ) -> Result<String, MujocoError> {
        init()?;
        let io = |source| MujocoError::Io {
            path: shown.into(),
            source,
        };
        let dir = tempfile::tempdir().map_err(io)?;
        let out = dir.path().join("robot.xml");
        let cout =
            CString::new(out.to_string_lossy().as_bytes()).map_err(|_| MujocoError::Load {
                file: out.display().to_string(),
                message: "path contains a NUL byte".into(),
            })?;
        let mut vfs = Vfs::new();
        vfs.add("robot.urdf", urdf.as_bytes())?;
        for (name, bytes) in assets {
            vfs.add(name, bytes)?;
        }
        let name = CString::new("robot.urdf").expect("no NUL");
        let mut error = vec![0 as c_char; 1024];

        // mj_saveLastXML writes what the last mj_loadXML of the process parsed: both under the
        // load lock, so no other load comes between.
        let _guard = LOAD_LOCK.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: the name is NUL-terminated and in the live VFS; error has the length we pass.
        let raw = unsafe {
            sys::mj_loadXML(
                name.as_ptr(),
                vfs.0.as_ref() as *const sys::mjVFS,
                error.as_mut_ptr(),
                error.len() as c_int,
            )
        };
        let Some(raw) = NonNull::new(raw) else {
            return Err(MujocoError::Load {
                file: shown.into(),
                message: error_text(&error),
            });
        };
        // SAFETY: raw is the model just loaded, deleted right after; out is a path in our
        // temporary directory.
        let saved = unsafe {
            let ok = sys::mj_saveLastXML(
                cout.as_ptr(),
                raw.as_ptr(),
                error.as_mut_ptr(),
                error.len() as c_int,
            );
            sys::mj_deleteModel(raw.as_ptr());
            ok
        };
        if saved == 0 {
            return Err(MujocoError::Load {
                file: shown.into(),
                message: error_text(&error),
            });
        }
        std::fs::read_to_string(&out).map_err(io)
    }

    /// Loads a model from one MJCF string (no includes).
    pub fn from_xml_string(xml: &str) -> Result<Model, MujocoError> {
        Self::from_memory("model.xml", &[("model.xml", xml)])
    }

    fn load(filename: &CStr, vfs: Option<&Vfs>, shown: &str) -> Result<Model, MujocoError> {
        init()?;
        let mut error = vec![0 as c_char; 1024];
        let vfs_ptr = vfs.map_or(std::ptr::null(), |v| v.0.as_ref() as *const sys::mjVFS);
        let raw = {
            let _guard = LOAD_LOCK.lock().unwrap_or_else(|p| p.into_inner());
            // SAFETY: filename is NUL-terminated, vfs is null or a live VFS, error has the
            // length we pass.
            unsafe {
                sys::mj_loadXML(
                    filename.as_ptr(),
                    vfs_ptr,
                    error.as_mut_ptr(),
                    error.len() as c_int,
                )
            }
        };
        match NonNull::new(raw) {
            Some(raw) => Ok(Model { raw }),
            None => Err(MujocoError::Load {
                file: shown.to_string(),
                message: error_text(&error),
            }),
        }
    }
}

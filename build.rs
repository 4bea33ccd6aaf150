//! Generates the MuJoCo 2.2 + OSMesa bindings (bindgen) and links both libraries.

use std::path::{Path, PathBuf};

/// Headers we bind, with the Debian package that provides each one.
const HEADERS: &[(&str, &str)] = &[
    ("mujoco/mujoco.h", "libmujoco-dev"),
    ("GL/osmesa.h", "libosmesa6-dev"),
];

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    git_commit();
    source_hash();
    let include_dirs = ["/usr/include", "/usr/local/include"];
    for (header, package) in HEADERS {
        if !include_dirs
            .iter()
            .any(|d| Path::new(d).join(header).exists())
        {
            panic!(
                "\n\nfloatsim: <{header}> was not found in {include_dirs:?}.\n\
                 Install it with: sudo apt-get install -y {package}\n\
                 (all build dependencies: sudo apt-get install -y libmujoco-dev libosmesa6-dev libclang-dev)\n"
            );
        }
    }

    println!("cargo:rustc-link-lib=mujoco");
    println!("cargo:rustc-link-lib=OSMesa");

    let bindings = bindgen::Builder::default()
        .header_contents("floatsim_wrapper.h", "#include <mujoco/mujoco.h>\n#include <GL/osmesa.h>\n")
        // Only what src/mujoco/ uses: keeps the generated surface small and reviewable.
        .allowlist_function("mj_(version|loadXML|saveLastXML|copyModel|deleteModel|makeData|deleteData|resetData|resetDataKeyframe|copyData|forward|step|kinematics|comPos|comVel|subtreeVel|jac|jacBody|jacSite|integratePos|differentiatePos|name2id|id2name|defaultVFS|makeEmptyFileVFS|deleteVFS|collision|camlight|checkPos|checkVel|checkAcc|tendon|crb|factorM|makeConstraint|transmission|projectConstraint|sensorPos|sensorVel|energyPos|energyVel|fwdVelocity|forwardSkip|compareFwdInv|Euler|RungeKutta|normalizeQuat)")
        .allowlist_function("mjv_(defaultOption|defaultCamera|defaultScene|defaultPerturb|makeScene|freeScene|updateScene)")
        .allowlist_function("mjr_(defaultContext|makeContext|freeContext|setBuffer|render|readPixels)")
        .allowlist_function("OSMesa(CreateContextExt|DestroyContext|MakeCurrent)")
        .allowlist_var("mju_user_(error|warning)")
        .allowlist_var("mjVERSION_HEADER|mjNWARNING|OSMESA_RGBA|GL_UNSIGNED_BYTE")
        .allowlist_type("mjtObj|mjtFramebuffer|mjtCatBit|mjtCamera|mjtWarning|mjtRndFlag|mjtVisFlag|mjtIntegrator|mjtEnableBit|mjtStage")
        .rustified_enum("mjtObj_|mjtFramebuffer_|mjtCatBit_|mjtCamera_|mjtWarning_|mjtIntegrator_|mjtEnableBit_|mjtStage_")
        .layout_tests(false)
        .derive_default(false)
        .generate_comments(false)
        .generate()
        .unwrap_or_else(|e| {
            panic!(
                "\n\nfloatsim: bindgen failed on the MuJoCo/OSMesa headers: {e}\n\
                 bindgen needs libclang: sudo apt-get install -y libclang-dev\n"
            )
        });

    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    bindings
        .write_to_file(out.join("mujoco_sys.rs"))
        .expect("OUT_DIR is writable");
}

/// `FLOATSIM_GIT_COMMIT`: the commit the binary was built from, for reports ("unknown" outside
/// a git checkout). Rebuilt when HEAD moves.
fn git_commit() {
    for f in [".git/HEAD", ".git/refs/heads"] {
        if Path::new(f).exists() {
            println!("cargo:rerun-if-changed={f}");
        }
    }
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=FLOATSIM_GIT_COMMIT={commit}");
}

/// `FLOATSIM_SOURCE_HASH`: FNV-1a over every file the binary is built from (src/, mjcf/,
/// Cargo.lock, build.rs), so that two builds of one commit with edits in between differ: a
/// sweep resumed by another build would mix two programs' results in one table.
fn source_hash() {
    fn files(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                files(&p, out);
            } else {
                out.push(p);
            }
        }
    }
    let mut all = vec![PathBuf::from("Cargo.lock"), PathBuf::from("build.rs")];
    for dir in ["src", "mjcf"] {
        println!("cargo:rerun-if-changed={dir}");
        files(Path::new(dir), &mut all);
    }
    println!("cargo:rerun-if-changed=Cargo.lock");
    all.sort();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for p in &all {
        let bytes = std::fs::read(p).unwrap_or_default();
        for b in p.to_string_lossy().bytes().chain([0u8]).chain(bytes) {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    println!("cargo:rustc-env=FLOATSIM_SOURCE_HASH={h:016x}");
}

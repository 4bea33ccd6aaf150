//! Class 2, unbounded memory: every input has a size or pixel budget, checked before anything
//! is allocated for it, and the offscreen buffer floatsim renders into is its own size, not
//! what a file asks for. Each case runs under a 1 GiB address-space limit (setrlimit in the
//! child), so a regression fails here instead of swapping; the largest legal render (4096²)
//! fits under it.

mod common;

use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The address space each child may use [bytes].
const LIMIT: u64 = 1 << 30;

/// Runs floatsim under [`LIMIT`].
fn floatsim_limited(args: &[&str]) -> Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_floatsim"));
    cmd.args(args);
    // SAFETY: setrlimit is async-signal-safe and touches no memory of the parent.
    unsafe {
        cmd.pre_exec(|| {
            let limit = libc::rlimit {
                rlim_cur: LIMIT,
                rlim_max: LIMIT,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &limit) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    cmd.output().expect("the binary runs")
}

fn assert_error(o: &Output, status: i32, message: &str) {
    assert_eq!(common::stderr(o), message);
    assert_eq!(common::exit_code(o), status);
}

/// A copy of the built-in scene with `from` replaced by `to` in `file`.
fn scene(dir: &Path, file: &str, from: &str, to: &str) -> PathBuf {
    let main = common::scene_copy(dir);
    common::edit(&dir.join(file), from, to);
    main
}

/// An element added to the cabin's `<asset>`.
fn scene_with_asset(dir: &Path, element: &str) -> PathBuf {
    scene(
        dir,
        "cabin.xml",
        "  <asset>\n",
        &format!("  <asset>\n    {element}\n"),
    )
}

/// A PNG whose header says `width × height` (RGB, 8 bit), all grey, compressed row by row.
fn huge_png(path: &Path, width: u32, height: u32) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut encoder = png::Encoder::new(file, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_compression(png::Compression::High);
    let mut writer = encoder.write_header().unwrap();
    let mut stream = writer.stream_writer().unwrap();
    let row = vec![128u8; width as usize * 3];
    for _ in 0..height {
        std::io::Write::write_all(&mut stream, &row).unwrap();
    }
    stream.finish().unwrap();
}

#[test]
fn an_mjcf_asking_for_a_100000_square_offscreen_buffer_renders_and_runs_in_floatsims_own() {
    let tmp = common::tempdir();
    let mjcf = scene(
        &tmp.path().join("scene"),
        "space_vehicle.xml",
        r#"offwidth="1280" offheight="960""#,
        r#"offwidth="100000" offheight="100000""#,
    );
    let png = tmp.path().join("view.png");
    let o = floatsim_limited(&[
        "render",
        "--mjcf",
        mjcf.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert_eq!(image::image_dimensions(&png).unwrap(), (640, 480));

    let out = tmp.path().join("run");
    let o = floatsim_limited(&[
        "run",
        "--mjcf",
        mjcf.to_str().unwrap(),
        "--duration",
        "0.2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    common::summary(&out);
}

#[test]
fn renders_are_refused_beyond_4096_squared_and_the_largest_fits() {
    let tmp = common::tempdir();
    let png = tmp.path().join("big.png");
    let o = floatsim_limited(&[
        "render",
        "--width",
        "16384",
        "--height",
        "16384",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_error(
        &o,
        1,
        "floatsim: error: --width 16384 --height 16384: an image has 1 to 16777216 pixels\n",
    );
    let o = floatsim_limited(&[
        "render",
        "--width",
        "2049",
        "--height",
        "2048",
        "--render-quality",
        "high",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_error(
        &o,
        1,
        "floatsim: error: --width 2049 --height 2048: an image has 1 to 16777216 pixels (twice that in each direction with --render-quality high)\n",
    );
    assert!(!png.exists());
    let o = floatsim_limited(&[
        "render",
        "--width",
        "4096",
        "--height",
        "4096",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert_eq!(common::exit_code(&o), 0, "{}", common::stderr(&o));
    assert_eq!(image::image_dimensions(&png).unwrap(), (4096, 4096));
}

#[test]
fn a_small_png_claiming_13000_squared_pixels_is_refused_before_decoding() {
    let tmp = common::tempdir();
    let png = tmp.path().join("huge.png");
    huge_png(&png, 13_000, 13_000);
    assert!(
        std::fs::metadata(&png).unwrap().len() < 1 << 20,
        "a small file"
    );
    let o = floatsim_limited(&["features", png.to_str().unwrap()]);
    assert_error(
        &o,
        2,
        &format!(
            "floatsim: error: '{}' is 13000×13000 pixels, more than the 16777216 (4096×4096) floatsim decodes\n",
            png.display()
        ),
    );
    // An image file larger than its budget is refused by its size (a sparse file: no disk used).
    let big = tmp.path().join("big.png");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(65 << 20)
        .unwrap();
    let o = floatsim_limited(&["features", big.to_str().unwrap()]);
    assert_error(
        &o,
        2,
        &format!(
            "floatsim: error: image '{}' is larger than 64 MB (the budget for images)\n",
            big.display()
        ),
    );
}

#[test]
fn devices_and_oversized_files_are_refused_as_state_config_and_model() {
    let tmp = common::tempdir();
    let o = floatsim_limited(&["cmm", "--state", "/dev/zero"]);
    assert_error(
        &o,
        1,
        "floatsim: error: state file '/dev/zero' is not a regular file (a device)\n",
    );
    let o = floatsim_limited(&["run", "--config", "/dev/zero"]);
    assert_error(
        &o,
        1,
        "floatsim: error: config file '/dev/zero' is not a regular file (a device)\n",
    );
    let o = floatsim_limited(&["model", "--mjcf", "/dev/zero"]);
    assert_error(
        &o,
        1,
        "floatsim: error: model file '/dev/zero' is not a regular file (a device)\n",
    );
    let fifo = tmp.path().join("fifo.toml");
    let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
    let o = floatsim_limited(&["run", "--config", fifo.to_str().unwrap()]);
    assert_error(
        &o,
        1,
        &format!(
            "floatsim: error: config file '{}' is not a regular file (a pipe)\n",
            fifo.display()
        ),
    );
    for (flag, name, what, limit) in [
        ("--config", "big.toml", "config file", "1 MB"),
        ("--mjcf", "big.xml", "model file", "16 MB"),
    ] {
        let big = tmp.path().join(name);
        std::fs::write(
            &big,
            vec![b' '; if limit == "1 MB" { 2 << 20 } else { 17 << 20 }],
        )
        .unwrap();
        let o = floatsim_limited(&["run", flag, big.to_str().unwrap()]);
        assert_error(
            &o,
            1,
            &format!(
                "floatsim: error: {what} '{}' is larger than {limit} (the budget for {what}s)\n",
                big.display()
            ),
        );
    }
    let big = tmp.path().join("big.json");
    std::fs::write(&big, vec![b' '; 2 << 20]).unwrap();
    let o = floatsim_limited(&["cmm", "--state", big.to_str().unwrap()]);
    assert_error(
        &o,
        1,
        &format!(
            "floatsim: error: state file '{}' is larger than 1 MB (the budget for state files)\n",
            big.display()
        ),
    );
}

#[test]
fn what_an_mjcf_makes_mujoco_allocate_is_budgeted_by_element_and_line() {
    let tmp = common::tempdir();
    let cases = [
        (
            r#"<texture name="huge" type="2d" builtin="checker" width="100000" height="100000"/>"#,
            "cabin.xml' line 19: <texture> width × height = 1e10 is beyond the budget of 16777216 pixels",
        ),
        (
            r#"<texture name="sky" type="skybox" builtin="gradient" width="2048" height="2048"/>"#,
            "cabin.xml' line 19: <texture> 6 faces × width × height = 25165824 is beyond the budget of 16777216 pixels",
        ),
        (
            r#"<hfield name="hf" nrow="100000" ncol="100000" size="1 1 1 1"/>"#,
            "cabin.xml' line 19: <hfield> nrow × ncol = 1e10 is beyond the budget of 16777216 cells",
        ),
    ];
    for (i, (element, message)) in cases.iter().enumerate() {
        let mjcf = scene_with_asset(&tmp.path().join(format!("scene{i}")), element);
        let o = floatsim_limited(&["model", "--mjcf", mjcf.to_str().unwrap()]);
        let dir = tmp.path().join(format!("scene{i}"));
        assert_error(
            &o,
            1,
            &format!("floatsim: error: '{}/{message}\n", dir.display()),
        );
    }
    let edits = [
        (
            "space_vehicle.xml",
            "  <visual>\n",
            "  <size nstack=\"1000000000\"/>\n  <visual>\n",
            "space_vehicle.xml' line 14: <size> nstack = 1e9 is beyond the budget of 6.4e7",
        ),
        (
            "space_vehicle.xml",
            r#"<quality offsamples="0"/>"#,
            r#"<quality offsamples="0" shadowsize="100000"/>"#,
            "space_vehicle.xml' line 18: <quality> shadowsize = 100000 is beyond the budget of 8192 px",
        ),
    ];
    for (i, (file, from, to, message)) in edits.iter().enumerate() {
        let dir = tmp.path().join(format!("edit{i}"));
        let mjcf = scene(&dir, file, from, to);
        let o = floatsim_limited(&["model", "--mjcf", mjcf.to_str().unwrap()]);
        assert_error(
            &o,
            1,
            &format!("floatsim: error: '{}/{message}\n", dir.display()),
        );
    }
    // A mesh file over the model budget, named by the asset that uses it.
    let dir = tmp.path().join("mesh");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::File::create(dir.join("huge.stl"))
        .unwrap()
        .set_len(17 << 20)
        .unwrap();
    let mjcf = scene_with_asset(&dir, r#"<mesh name="huge" file="huge.stl"/>"#);
    let o = floatsim_limited(&["model", "--mjcf", mjcf.to_str().unwrap()]);
    assert_error(
        &o,
        1,
        &format!(
            "floatsim: error: mesh file '{}' is larger than 16 MB (the budget for mesh files)\n",
            dir.join("huge.stl").display()
        ),
    );
    // An include of a device.
    let dir = tmp.path().join("include");
    let mjcf = scene_with_asset(&dir, "");
    common::edit(
        &mjcf,
        "  <visual>\n",
        "  <include file=\"/dev/zero\"/>\n  <visual>\n",
    );
    let o = floatsim_limited(&["model", "--mjcf", mjcf.to_str().unwrap()]);
    assert_error(
        &o,
        1,
        "floatsim: error: model file '/dev/zero' is not a regular file (a device)\n",
    );
}

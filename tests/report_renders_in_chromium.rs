//! `report.html` as a reader sees it, in headless Chromium (Debian's `chromium`, which `.ci/run`
//! installs): a screenshot is taken; in the rendered page every image has loaded, and the
//! results and parameters tables have one column per stack; the page has no literal backticks;
//! and every axis of every plot (`figures.json`, the labels the plotting code drew) has distinct
//! labels free of float noise. The page of a large turn (`floatsim reorient`, with its attitude
//! figures) and a random sweep's `sweep.html` load with every image too, and neither is wider
//! than a 1300 px window.

mod common;

use std::path::Path;
use std::process::Command;

fn chromium(args: &[&str]) -> std::process::Output {
    Command::new("chromium")
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--hide-scrollbars",
        ])
        .args(args)
        .output()
        .expect("`chromium` runs (install Debian's chromium package: .ci/run does)")
}

/// The report with a script that, once every image has loaded or failed, writes what it found
/// (and how wide the page is) into the page for `--dump-dom`.
fn with_image_check(report: &Path) -> std::path::PathBuf {
    let html = std::fs::read_to_string(report).unwrap();
    let script = r#"<script>
window.addEventListener('load', () => {
  const bad = [...document.images].filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src'));
  const p = document.createElement('pre');
  p.id = 'image-check';
  p.textContent = 'width ' + document.documentElement.scrollWidth + ' images ' + document.images.length + ' broken [' + bad.join(' ') + ']';
  document.body.appendChild(p);
});
</script></body>"#;
    let checked = report.with_file_name("report_check.html");
    std::fs::write(&checked, html.replace("</body>", script)).unwrap();
    checked
}

/// The `<th>` cells of the first row of the table with `id`, in the dumped DOM.
fn header_cells(dom: &str, id: &str) -> usize {
    let table = &dom[dom
        .find(&format!("<table id=\"{id}\""))
        .unwrap_or_else(|| panic!("table {id}"))..];
    let row = &table[..table.find("</tr>").unwrap()];
    row.matches("<th").count()
}

fn check_figures(manifest: &Path) -> usize {
    let figures: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(manifest).unwrap()).unwrap();
    let mut axes = 0;
    for f in figures.as_array().unwrap() {
        for a in f["axes"].as_array().unwrap() {
            let labels: Vec<&str> = a["labels"]
                .as_array()
                .unwrap()
                .iter()
                .map(|l| l.as_str().unwrap())
                .collect();
            let what = format!("{} {} axis of panel {}", f["png"], a["axis"], a["panel"]);
            assert!(labels.len() >= 2, "{what}: {labels:?}");
            let mut unique = labels.clone();
            unique.sort();
            unique.dedup();
            assert_eq!(
                unique.len(),
                labels.len(),
                "{what}: repeated labels {labels:?}"
            );
            for l in &labels {
                assert!(
                    floatsim::report::ticks::is_clean(l),
                    "{what}: noisy label {l:?}"
                );
            }
            axes += 1;
        }
    }
    axes
}

/// Loads `page` in a 1300 px window: its DOM and how many images loaded (all of them, and the
/// page no wider than the window, or this fails).
fn loaded_in_chromium(page: &Path) -> (String, usize) {
    let o = chromium(&[
        "--window-size=1300,1000",
        "--virtual-time-budget=20000",
        "--dump-dom",
        &format!("file://{}", with_image_check(page).display()),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let dom = String::from_utf8_lossy(&o.stdout).to_string();
    let check = dom
        .split("<pre id=\"image-check\">")
        .nth(1)
        .and_then(|r| r.split("</pre>").next())
        .expect("the check script ran")
        .to_string();
    assert!(check.ends_with("broken []"), "{}: {check}", page.display());
    let words: Vec<&str> = check.split(' ').collect();
    let width: usize = words[1].parse().unwrap();
    assert!(
        width <= 1300,
        "{} is {width} px wide in a 1300 px window",
        page.display()
    );
    (dom, words[3].parse().unwrap())
}

#[test]
fn a_large_turn_and_a_random_sweep_render_with_every_image_in_1300_px() {
    let tmp = common::tempdir();
    let turn = tmp.path().join("turn");
    let o = common::floatsim(&[
        "reorient",
        "--duration",
        "2",
        "--no-images",
        "--out",
        turn.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let html = std::fs::read_to_string(turn.join("report.html")).unwrap();
    for figure in [
        "base_attitude.png",
        "attitude_from_start.png",
        "attitude_error.png",
    ] {
        assert!(html.contains(figure), "the turn's page shows {figure}");
    }
    let (_, loaded) = loaded_in_chromium(&turn.join("report.html"));
    assert!(loaded >= 10, "{loaded} images on the turn's page");
    check_figures(&turn.join("figures.json"));

    let spec = tmp.path().join("random.toml");
    std::fs::write(
        &spec,
        "[base]\nstack = \"VS << (CMC + JOINTS)\"\nduration = 0.2\nimages = false\n\
         [axes]\nyaw_target = { from = 0.2, to = 0.8 }\nstack = [\"VS << (CMC + JOINTS)\", \"(VS / P) << (CMC + JOINTS)\"]\n\
         [sampling]\nmode = \"random\"\nsamples = 3\nseed = 1\n",
    )
    .unwrap();
    let sweep = tmp.path().join("sweep");
    let o = common::floatsim(&[
        "sweep",
        spec.to_str().unwrap(),
        "--jobs",
        "2",
        "--out",
        sweep.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let (dom, loaded) = loaded_in_chromium(&sweep.join("sweep.html"));
    // Two axes, five figures each.
    assert_eq!(loaded, 2 * 5, "images on the sweep page");
    assert_eq!(header_cells(&dom, "runs"), 3 + 2 + 31 + 1, "the runs table");
    check_figures(&sweep.join("figures.json"));
}

#[test]
fn the_report_renders_with_every_image_and_a_column_per_stack() {
    let tmp = common::tempdir();
    let out = tmp.path().join("rep");
    let o = common::floatsim(&[
        "reproduce",
        "--duration",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", common::stderr(&o));
    let report = out.join("report.html");
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(!html.contains('`'), "a literal backtick in the page");
    for needle in [
        "commit",
        "MuJoCo",
        "machine",
        "Ground truth",
        "<table id=\"parameters\"",
    ] {
        assert!(html.contains(needle), "the page states {needle}");
    }

    let shot = tmp.path().join("report.png");
    let o = chromium(&[
        "--window-size=1280,2400",
        &format!("--screenshot={}", shot.display()),
        &format!("file://{}", report.display()),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let png = image::open(&shot).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (1280, 2400));
    // Not a blank page: text and figures make many distinct shades.
    let mut shades: Vec<[u8; 3]> = png.pixels().step_by(97).map(|p| p.0).collect();
    shades.sort();
    shades.dedup();
    assert!(
        shades.len() > 50,
        "the screenshot looks blank ({} shades)",
        shades.len()
    );

    let (dom, loaded) = loaded_in_chromium(&report);
    // 4 comparison figures, and per stack 8 figures and 6 snapshots.
    assert!(loaded >= 4 + 6 * (8 + 6), "{loaded} images");
    let stacks = floatsim::runs::reproduce::STACKS.len();
    assert_eq!(
        header_cells(&dom, "results"),
        stacks + 1,
        "a column per stack and the row names"
    );
    assert_eq!(header_cells(&dom, "parameters"), stacks + 1);

    let mut axes = check_figures(&out.join("figures.json"));
    for s in floatsim::runs::reproduce::STACKS {
        axes += check_figures(&out.join(s.name).join("figures.json"));
    }
    assert!(axes > 6 * 8 * 2, "{axes} axes checked");
}

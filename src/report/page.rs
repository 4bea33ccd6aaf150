//! The report page (`report.html` and `report.md`) of a reproduction: a table per stack, plots and frames.

use std::fmt::Write as _;
use std::path::Path;

use crate::report::summary::Summary;

/// One stack's entry on the page: its name, its directory (relative) and its summary or error.
pub struct Entry<'a> {
    /// The paper's name.
    pub name: &'a str,
    /// The run's figures, or why it failed.
    pub summary: Result<&'a Summary, &'a str>,
    /// Real-time factor of the run.
    pub realtime_factor: Option<f64>,
}

fn fmt(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "–".into()
    }
}

fn rows(s: &Summary) -> Vec<(&'static str, String)> {
    vec![
        ("stack", s.stack.clone()),
        (
            "initial → final visual error [px]",
            format!(
                "{} → {}",
                fmt(s.initial_visual_error_px, 1),
                fmt(s.final_visual_error_px, 2)
            ),
        ),
        (
            "time to converge (< 2 px) [s]",
            s.converged_at_s.map_or("never".into(), |t| fmt(t, 1)),
        ),
        (
            "base yaw final, commanded / ground truth [deg]",
            format!(
                "{} / {}",
                fmt(s.final_base_yaw_commanded_deg, 2),
                fmt(s.final_base_yaw_measured_deg, 2)
            ),
        ),
        (
            "base yaw max |commanded − ground truth| [deg]",
            fmt(s.max_base_yaw_error_deg, 3),
        ),
        (
            "base orientation max error [deg]",
            fmt(s.max_base_orientation_error_deg, 3),
        ),
        (
            "camera yaw, measured [deg]",
            fmt(s.final_camera_yaw_measured_deg, 2),
        ),
        (
            "CoM drift, measured / controller model [mm]",
            format!(
                "{} / {}",
                fmt(s.com_drift_mm, 4),
                fmt(s.commanded_com_drift_mm, 1)
            ),
        ),
        (
            "max ‖p‖ [kg·m/s], max ‖L‖ [kg·m²/s] (measured)",
            format!(
                "{:.2e}, {:.2e}",
                s.max_linear_momentum, s.max_angular_momentum
            ),
        ),
        (
            "max ‖A q̇*‖ (commanded)",
            format!("{:.2e}", s.max_commanded_momentum),
        ),
        ("max |torso yaw| / limit", fmt(s.max_torso_yaw_ratio, 3)),
        ("self-collisions", s.self_collisions.mode.clone()),
        (
            "self-contact ticks; links",
            if s.self_collisions.ticks == 0 {
                "none".into()
            } else {
                format!(
                    "{}; {}",
                    s.self_collisions.ticks,
                    s.self_collisions.pairs.join(", ")
                )
            },
        ),
        (
            "max interpenetration [mm]",
            fmt(s.self_collisions.max_penetration_mm, 2),
        ),
        (
            "min link distance, ground truth / controller model [mm]",
            format!(
                "{} / {}",
                s.min_self_distance_mm
                    .measured
                    .map_or("–".into(), |d| fmt(d, 1)),
                s.min_self_distance_mm
                    .commanded
                    .map_or("–".into(), |d| fmt(d, 1))
            ),
        ),
        ("QP failures", s.qp_failures.to_string()),
        (
            "features lost [control ticks]",
            s.features_lost_ticks.to_string(),
        ),
        (
            "feet drift [mm]",
            s.feet_drift_mm.map_or("–".into(), |d| fmt(d, 4)),
        ),
        (
            "interrupted",
            if s.interrupted {
                "yes".into()
            } else if let Some(why) = &s.stopped_early {
                format!("stopped: {why}")
            } else {
                "no".into()
            },
        ),
    ]
}

const FIGURES: [(&str, &str); 8] = [
    (
        "camera_start.png",
        "on-board camera at the start: detected (green) and desired (red) features (Fig. 3)",
    ),
    ("camera_end.png", "on-board camera at the end"),
    (
        "base_yaw.png",
        "base yaw, commanded vs ground truth (Fig. 4a/5a)",
    ),
    ("joints.png", "joints that move (Fig. 4a/5a)"),
    ("visual_error.png", "visual error (Fig. 4b/5b)"),
    ("momentum.png", "centroidal momentum (Fig. 5c)"),
    ("com.png", "CoM (Fig. 5c)"),
    (
        "self_distance.png",
        "nearest pair of links, ground truth and controller model",
    ),
];

/// Writes `report.html` and `report.md` in `dir` (files of each stack in `dir/<name>/`).
pub fn write(
    dir: &Path,
    entries: &[Entry],
    notes: &[String],
) -> Result<(), crate::report::atomic::WriteError> {
    let mut html = String::from(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>floatsim: reproduction of Mingo Hoffman &amp; Paolillo (ICRA 2021)</title>\
         <style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;color:#222}table{border-collapse:collapse;margin:1em 0}\
         td,th{border:1px solid #ccc;padding:4px 8px;text-align:left}th{background:#f3f3f3}img{max-width:100%}\
         .figs{display:grid;grid-template-columns:1fr 1fr;gap:8px}.figs figure{margin:0}figcaption{font-size:90%;color:#555}</style></head><body>\n",
    );
    let mut md =
        String::from("# floatsim: reproduction of Mingo Hoffman & Paolillo (ICRA 2021)\n\n");
    html.push_str("<h1>floatsim: reproduction of Mingo Hoffman &amp; Paolillo (ICRA 2021)</h1>\n");
    html.push_str("<p>What the controller <em>commanded</em> against what MuJoCo <em>says happened</em> (ground truth), for the paper's stacks.</p>\n");
    for n in notes {
        let _ = writeln!(html, "<p>{}</p>", escape(n));
        let _ = writeln!(md, "{n}\n");
    }
    // One comparison table, a column per stack.
    let ok: Vec<(&str, &Summary)> = entries
        .iter()
        .filter_map(|e| e.summary.ok().map(|s| (e.name, s)))
        .collect();
    if !ok.is_empty() {
        html.push_str("<h2>Comparison</h2><table><tr><th></th>");
        md.push_str("## Comparison\n\n| |");
        for (name, _) in &ok {
            let _ = write!(html, "<th>{name}</th>");
            let _ = write!(md, " {name} |");
        }
        html.push_str("</tr>\n");
        md.push('\n');
        md.push_str(&"|---".repeat(ok.len() + 1));
        md.push_str("|\n");
        let table: Vec<Vec<(&str, String)>> = ok.iter().map(|(_, s)| rows(s)).collect();
        for r in 0..table[0].len() {
            let _ = write!(html, "<tr><th>{}</th>", escape(table[0][r].0));
            let _ = write!(md, "| {} |", table[0][r].0.replace('|', "\\|"));
            for col in &table {
                let _ = write!(html, "<td>{}</td>", escape(&col[r].1));
                let _ = write!(md, " {} |", col[r].1.replace('|', "\\|"));
            }
            html.push_str("</tr>\n");
            md.push('\n');
        }
        html.push_str("</table>\n");
        md.push('\n');
    }
    if dir.join("torso_yaw_all.png").exists() {
        html.push_str("<h2>Torso yaw of all stacks (Fig. 6)</h2><img src=\"torso_yaw_all.png\">\n");
        md.push_str("## Torso yaw of all stacks (Fig. 6)\n\n![torso yaw](torso_yaw_all.png)\n\n");
    }
    if dir.join("self_distance_all.png").exists() {
        html.push_str("<h2>Nearest links of all stacks</h2><img src=\"self_distance_all.png\">\n");
        md.push_str(
            "## Nearest links of all stacks\n\n![self distance](self_distance_all.png)\n\n",
        );
    }
    for e in entries {
        let _ = writeln!(html, "<h2>{}</h2>", e.name);
        let _ = writeln!(md, "## {}\n", e.name);
        match e.summary {
            Err(err) => {
                let _ = writeln!(html, "<p><b>failed:</b> {}</p>", escape(err));
                let _ = writeln!(md, "**failed:** {err}\n");
            }
            Ok(s) => {
                if let Some(f) = e.realtime_factor {
                    let _ = writeln!(html, "<p>{} s simulated, {:.1}× real time. Files: <a href=\"{n}/\">{n}/</a> (timeseries.csv, summary.json, config.toml).</p>", fmt(s.sim_time_s, 1), f, n = e.name);
                    let _ = writeln!(
                        md,
                        "{} s simulated, {:.1}× real time. Files in `{}/`.\n",
                        fmt(s.sim_time_s, 1),
                        f,
                        e.name
                    );
                }
                html.push_str("<div class=\"figs\">");
                let mut figures: Vec<(String, String)> = FIGURES
                    .iter()
                    .map(|(f, c)| (f.to_string(), c.to_string()))
                    .collect();
                for i in 0..4 {
                    figures.push((
                        format!("external_{i}.png"),
                        format!("external view {i} (Fig. 7)"),
                    ));
                }
                figures.push(("camera.gif".into(), "on-board camera over time".into()));
                for (file, caption) in figures {
                    if dir.join(e.name).join(&file).exists() {
                        let _ = write!(
                            html,
                            "<figure><img src=\"{}/{file}\"><figcaption>{}</figcaption></figure>",
                            e.name,
                            escape(&caption)
                        );
                        let _ = writeln!(md, "![{caption}]({}/{file})", e.name);
                    }
                }
                html.push_str("</div>\n");
                md.push('\n');
            }
        }
    }
    html.push_str("</body></html>\n");
    crate::report::atomic::write_atomic(&dir.join("report.html"), html.as_bytes())?;
    crate::report::atomic::write_atomic(&dir.join("report.md"), md.as_bytes())
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

//! The built-in cabin (`mjcf/cabin.xml`) as an element tree, edited for the scene that loads it:
//! the pattern turned to the wall behind the robot, or, around a profile's robot, the pattern
//! placed for its camera, the external views aimed at its base, and the cabin's classes and
//! colours made floatsim's own.

use crate::scene::pattern::Pattern;
use crate::scene::xml::{Element, Node};

/// The cabin's file, as the built-in scenes include it.
const TEXT: &str = include_str!("../../mjcf/cabin.xml");
/// The pattern's body.
const PATTERN: &str = "pattern";
/// The body the built-in cabin's external views aim at (COMAN's base).
const COMAN_BASE: &str = "Waist";
/// The half-way line of sight the built-in pattern is centred on: the 0.8 rad task's, 0.4 rad.
const PATTERN_TURN: f64 = 0.4;

/// The cabin's tree.
fn tree() -> Element {
    Element::parse(TEXT).expect("the built-in cabin is XML")
}

/// The numbers of attribute `key` of `e` (none if it lacks it).
fn numbers(e: &Element, key: &str) -> Vec<f64> {
    e.attr(key)
        .unwrap_or("")
        .split_whitespace()
        .filter_map(|v| v.parse().ok())
        .collect()
}

/// `cabin.xml` with the pattern turned about the vertical through the cabin's centre (where the
/// CoM starts) from the 0.4 rad line of sight to the 180° one, 1.85 m away: it faces the camera
/// after a half turn.
pub fn pattern_behind() -> String {
    let mut cabin = tree();
    let body = cabin
        .find_mut("body", PATTERN)
        .expect("the cabin has the pattern");
    let (pos, axes) = (numbers(body, "pos"), numbers(body, "xyaxes"));
    let (s, c) = (std::f64::consts::PI - PATTERN_TURN).sin_cos();
    let turn = |x: f64, y: f64| (c * x - s * y, s * x + c * y);
    // 2 m from the camera along the diagonal of the front fits; straight back it would be in the
    // back wall (x = −2 m): 1.85 m from the centre, as far as the front pattern is in x.
    let (px, py) = turn(pos[0], pos[1]);
    let shrink = 1.85 / (px * px + py * py).sqrt();
    let (px, py) = (px * shrink, py * shrink);
    let (ax, ay) = turn(axes[0], axes[1]);
    let (bx, by) = turn(axes[3], axes[4]);
    body.set_attr("pos", format!("{px:.6} {py:.6} {}", pos[2]));
    body.set_attr(
        "xyaxes",
        format!("{ax:.6} {ay:.6} {} {bx:.6} {by:.6} {}", axes[2], axes[5]),
    );
    cabin.write()
}

/// The cabin around a profile's robot: the pattern at `pattern`, the external views aimed at
/// `base`, and classes of floatsim's own, so that the robot's defaults never clash with them.
pub fn around(pattern: &Pattern, base: &str) -> Element {
    let mut cabin = tree();
    let body = cabin
        .find_mut("body", PATTERN)
        .expect("the cabin has the pattern");
    *body = pattern_body(pattern);
    cabin.visit_mut(&mut |e| {
        if e.name == "default" && e.attr("class") == Some("cabin") {
            // An explicit colour: a robot file's default geom rgba would override the material.
            for geom in e.elements_mut().filter(|g| g.name == "geom") {
                geom.set_attr("rgba", "0.86 0.86 0.88 1".into());
            }
        }
        for (key, from, to) in [
            ("class", "cabin", "floatsim_cabin"),
            ("class", "pattern", "floatsim_pattern"),
            ("target", COMAN_BASE, base),
        ] {
            if e.attr(key) == Some(from) {
                e.set_attr(key, to.into());
            }
        }
    });
    cabin
}

/// The pattern's body: a white panel with four green dots and a site on each, at `pattern`.
fn pattern_body(pattern: &Pattern) -> Element {
    let num = crate::scene::compose::num;
    let nums = crate::scene::compose::nums;
    let (pos, xyaxes) = pattern.placement();
    let h = pattern.side / 2.0;
    let scale = pattern.side / 0.3;
    let mut body = Element::new(
        "body",
        &[
            ("name", PATTERN.into()),
            ("childclass", "floatsim_pattern".into()),
            ("pos", pos),
            ("xyaxes", xyaxes),
        ],
    );
    let mut add = |e: Element| body.children.push(Node::Element(e));
    add(Element::new(
        "inertial",
        &[
            ("pos", "0 0 0".into()),
            ("mass", "1e-9".into()),
            ("diaginertia", "1e-12 1e-12 1e-12".into()),
        ],
    ));
    add(Element::new(
        "geom",
        &[
            ("name", "pattern_panel".into()),
            ("type", "box".into()),
            ("pos", "0 0 -0.005".into()),
            (
                "size",
                format!("{} {} 0.005", num(0.25 * scale), num(0.25 * scale)),
            ),
            ("material", "pattern_panel".into()),
            ("rgba", "0.97 0.97 0.97 1".into()),
        ],
    ));
    let corners = [(-h, h), (h, h), (h, -h), (-h, -h)];
    for (i, (u, v)) in corners.iter().enumerate() {
        add(Element::new(
            "geom",
            &[
                ("name", format!("dot{i}")),
                ("type", "cylinder".into()),
                ("pos", format!("{} 0.002", nums(&[*u, *v]))),
                ("size", format!("{} 0.002", num(0.0225 * scale))),
                ("material", "pattern_dot".into()),
                ("rgba", "0.1 0.8 0.1 1".into()),
            ],
        ));
    }
    for (i, (u, v)) in corners.iter().enumerate() {
        add(Element::new(
            "site",
            &[
                ("name", format!("dot{i}")),
                ("pos", format!("{} 0.002", nums(&[*u, *v]))),
            ],
        ));
    }
    body
}

/// The names `tree` gives its elements, by tag (`default` for its classes), with the element.
pub fn names(tree: &Element) -> Vec<(&str, &str, &Element)> {
    tree.descendants()
        .into_iter()
        .filter_map(|e| {
            let key = if e.name == "default" { "class" } else { "name" };
            e.attr(key).map(|n| (e.name.as_str(), n, e))
        })
        .collect()
}

/// The first element of `robot` named like an element of its kind of `cabin` (MuJoCo would
/// refuse the scene, naming a line of floatsim's text), as a message; with the element's line
/// in the robot's file if `lines`.
pub fn first_clash(robot: &Element, cabin: &Element, lines: bool) -> Option<String> {
    let kind = |tag: &str| if tag == "freejoint" { "joint" } else { tag }.to_string();
    let taken = names(cabin);
    let (tag, name, e) = names(robot).into_iter().find(|(tag, name, _)| {
        taken
            .iter()
            .any(|(t, n, _)| kind(t) == kind(tag) && n == name)
    })?;
    let what = if tag == "default" {
        "default class".to_string()
    } else {
        kind(tag)
    };
    let at = if lines && e.line > 0 {
        format!(" at line {}", e.line)
    } else {
        String::new()
    };
    let same_kind: Vec<&str> = taken
        .iter()
        .filter(|(t, _, _)| kind(t) == kind(tag))
        .map(|(_, n, _)| *n)
        .collect();
    Some(format!(
        "{what} '{name}'{at} has the name of a {what} of floatsim's cabin (its names: {}): rename it",
        same_kind.join(", ")
    ))
}

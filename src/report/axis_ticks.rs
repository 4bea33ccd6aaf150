//! Axis ticks: where an axis gets its tick marks and what their labels say.
//!
//! Linear axes get 1-2-5 steps and exactly as many decimals as the step needs; values far from 1
//! move a power of 10³ into the axis title (`×10⁻³`), so a label never reads `0.00012` next to
//! `0.00013` or `9999999998`. Log axes get decades (`10⁻⁶`), thinned when there are many. Tick
//! values are exact decimals (parsed from their digits), so no label shows float noise.

/// The ticks of one axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Ticks {
    /// Labelled tick positions (in data units).
    pub major: Vec<f64>,
    /// Unlabelled grid positions.
    pub minor: Vec<f64>,
    /// One label per major tick.
    pub labels: Vec<String>,
    /// A factor moved into the axis title (`×10⁻³`), if any.
    pub scale: Option<String>,
}

impl Ticks {
    /// The label of the major tick at `value`, or an empty string off the ticks.
    pub fn label(&self, value: f64) -> String {
        self.major
            .iter()
            .position(|m| (m - value).abs() <= 1e-12 * m.abs().max(f64::MIN_POSITIVE))
            .map_or(String::new(), |i| self.labels[i].clone())
    }

    /// `title` with the scale factor appended (`distance [mm] ×10⁻³`).
    pub fn title(&self, title: &str) -> String {
        match &self.scale {
            Some(s) => format!("{title} {s}"),
            None => title.to_string(),
        }
    }
}

/// `digits · 10^exponent`, exactly as the decimal it names (no accumulated float error).
fn decimal(digits: i64, exponent: i32) -> f64 {
    format!("{digits}e{exponent}").parse().unwrap_or(f64::NAN)
}

/// Superscript digits for an exponent: `-6` → `⁻⁶`.
fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect()
}

/// `x` with `decimals` decimals, a typographic minus, and never `−0`.
fn fixed(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        return s.trim_start_matches('-').to_string();
    }
    s.replace('-', "−")
}

/// About `target` labelled ticks on `[lo, hi]` with a 1-2-5 step.
pub fn linear(lo: f64, hi: f64, target: usize) -> Ticks {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    // The 1-2-5 step nearest (hi − lo) / target, smaller until at least three ticks fit.
    let raw = (hi - lo) / target.max(1) as f64;
    let mut e = raw.log10().floor() as i32;
    let f = raw / 10f64.powi(e);
    // The nearest nice number (Heckbert's thresholds).
    let mut k: i64 = match f {
        f if f < 1.5 => 1,
        f if f < 3.5 => 2,
        f if f < 7.5 => 5,
        _ => {
            e += 1;
            1
        }
    };
    let ticks = |k: i64, e: i32| {
        let step = decimal(k, e);
        ((lo / step).ceil() as i64, (hi / step).floor() as i64)
    };
    while ticks(k, e).1 - ticks(k, e).0 < 2 {
        (k, e) = match k {
            5 => (2, e),
            2 => (1, e),
            _ => (5, e - 1),
        };
    }
    let (first, last) = ticks(k, e);
    let major: Vec<f64> = (first..=last).map(|i| decimal(i * k, e)).collect();
    // Half steps: (2i + 1) · k · 5 · 10^(e−1).
    let minor: Vec<f64> = ((first - 1)..=last)
        .map(|i| decimal((2 * i + 1) * k * 5, e - 1))
        .filter(|v| *v > lo && *v < hi)
        .collect();
    let largest = major.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Engineering notation when plain labels would be long: a power of 10³ into the title.
    let power = if largest >= 1e5 || (largest > 0.0 && largest < 1e-3) {
        3 * (largest.log10() / 3.0).floor() as i32
    } else {
        0
    };
    let decimals = (power - e).max(0) as usize;
    let labels = (first..=last)
        .map(|i| fixed(decimal(i * k, e - power), decimals))
        .collect();
    Ticks {
        major,
        minor,
        labels,
        scale: (power != 0).then(|| format!("×10{}", superscript(power))),
    }
}

/// A positive number as a log axis labels it: plain for 10⁻³…10⁴, else `10⁻⁶` or `2×10⁻⁶`.
fn log_label(v: f64) -> String {
    let e = v.log10().floor() as i32;
    let m = (v / 10f64.powi(e) * 1000.0).round() / 1000.0;
    if (-3..4).contains(&e) {
        return fixed(v, (-e).max(0) as usize);
    }
    if (m - 1.0).abs() < 1e-9 {
        format!("10{}", superscript(e))
    } else {
        format!("{m}×10{}", superscript(e))
    }
}

/// Ticks of a log axis on `[lo, hi]` (both > 0): decades, at most about eight labelled.
pub fn log(lo: f64, hi: f64) -> Ticks {
    let (lo, hi) = if lo > 0.0 && hi > lo && hi.is_finite() {
        (lo, hi)
    } else {
        (1e-3, 1.0)
    };
    let (d0, d1) = (lo.log10().ceil() as i32, hi.log10().floor() as i32);
    let decades = d1 - d0 + 1;
    if decades < 2 {
        // Less than two decades in view: 1-2-5 multiples give enough labels.
        let mut major = Vec::new();
        for d in (d0 - 1)..=(d1 + 1) {
            for m in [1, 2, 5] {
                let v = decimal(m, d);
                if v >= lo && v <= hi {
                    major.push(v);
                }
            }
        }
        let labels = major.iter().map(|v| log_label(*v)).collect();
        return Ticks {
            major,
            minor: Vec::new(),
            labels,
            scale: None,
        };
    }
    let every = ((decades + 7) / 8).max(1);
    let major: Vec<f64> = (d0..=d1)
        .filter(|d| (d - d0) % every == 0)
        .map(|d| decimal(1, d))
        .collect();
    let minor: Vec<f64> = if every == 1 && decades <= 6 {
        ((d0 - 1)..=d1)
            .flat_map(|d| (2..10).map(move |m| decimal(m, d)))
            .filter(|v| *v > lo && *v < hi)
            .collect()
    } else {
        (d0..=d1)
            .filter(|d| (d - d0) % every != 0)
            .map(|d| decimal(1, d))
            .collect()
    };
    let labels = major.iter().map(|v| log_label(*v)).collect();
    Ticks {
        major,
        minor,
        labels,
        scale: None,
    }
}

/// Whether a label is free of float noise: at most 10 significant digits, no run of five 9s and
/// no five 0s before a last non-zero digit (rounding residue), no `e` notation, no negative zero
/// (`0.30000000000000004` and `9999999998` are noise).
pub fn is_clean(label: &str) -> bool {
    let digits: String = label.chars().filter(|c| c.is_ascii_digit()).collect();
    let significant = digits.trim_start_matches('0').trim_end_matches('0');
    let zero = digits.chars().all(|c| c == '0');
    significant.len() <= 10
        && !significant.contains("99999")
        && !significant.contains("00000")
        && !label.contains('e')
        && !(zero && label.starts_with('−'))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn assert_good(t: &Ticks) {
        assert!(t.major.len() >= 2, "{t:?}");
        let mut seen = std::collections::BTreeSet::new();
        for l in &t.labels {
            assert!(is_clean(l), "noisy label {l:?} in {t:?}");
            assert!(seen.insert(l.clone()), "label {l:?} twice in {t:?}");
        }
    }

    #[test]
    fn float_noise_is_not_clean() {
        for noisy in [
            "9999999998",
            "0.30000000000000004",
            "1.0000001",
            "−0.0",
            "1e-6",
            "0.99999997",
        ] {
            assert!(!is_clean(noisy), "{noisy}");
        }
        for clean in ["0.0", "−0.25", "662.8834", "10⁻⁶", "2×10⁻⁶", "1000"] {
            assert!(is_clean(clean), "{clean}");
        }
    }

    #[test]
    fn the_momentum_and_com_axes_read_cleanly() {
        // ‖p‖ from 1e-16 to 1e-7: decades, one label each.
        let t = log(3e-17, 2e-7);
        assert_eq!(
            t.labels,
            [
                "10⁻¹⁶",
                "10⁻¹⁵",
                "10⁻¹⁴",
                "10⁻¹³",
                "10⁻¹²",
                "10⁻¹¹",
                "10⁻¹⁰",
                "10⁻⁹",
                "10⁻⁸",
                "10⁻⁷"
            ]
            .iter()
            .step_by(2)
            .map(|s| s.to_string())
            .collect::<Vec<_>>()
        );
        // A CoM drift of a few tenths of a micrometre, in mm.
        let t = linear(-0.00021, 0.00013, 6);
        assert_eq!(t.scale.as_deref(), Some("×10⁻⁶"));
        assert_eq!(t.labels, ["−200", "−150", "−100", "−50", "0", "50", "100"]);
        // Time.
        assert_eq!(
            linear(0.0, 60.0, 8).labels,
            ["0", "10", "20", "30", "40", "50", "60"]
        );
        // Visual error from 500 px down to 0.3 px.
        assert_eq!(log(0.2, 600.0).labels, ["1", "10", "100"]);
        assert_eq!(log(0.15, 0.9).labels, ["0.2", "0.5"]);
        assert_eq!(
            linear(1e9, 3e9, 4).labels,
            ["1.0", "1.5", "2.0", "2.5", "3.0"]
        );
    }

    proptest! {
        #[test]
        fn linear_labels_are_distinct_and_clean(lo in -1e12f64..1e12, span_exp in -12.0f64..12.0, n in 3usize..12) {
            let hi = lo + 10f64.powf(span_exp);
            // Ranges a plot meets: at least a millionth of their magnitude wide.
            prop_assume!(hi > lo && (hi - lo) >= 1e-6 * lo.abs().max(hi.abs()));
            assert_good(&linear(lo, hi, n));
        }

        #[test]
        fn log_labels_are_distinct_and_clean(lo_exp in -300.0f64..300.0, decades in 0.3f64..30.0) {
            let lo = 10f64.powf(lo_exp);
            let hi = 10f64.powf(lo_exp + decades);
            prop_assume!(hi.is_finite() && lo > 0.0);
            let t = log(lo, hi);
            prop_assume!(t.major.len() >= 2);
            assert_good(&t);
        }
    }
}

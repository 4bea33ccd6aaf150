//! Lines in pixels: split at sharp reversals and cut into dashes, then stroked.

use super::*;

/// Splits a pixel polyline where it turns back sharply (an inner angle under 60°): plotters
/// joins thick lines with miters, and at a near reversal the inner miter point lies far away,
/// a spike out of the data. Under 60° the join stays within a line width.
fn smooth_runs(points: &[(i32, i32)]) -> Vec<Vec<(i32, i32)>> {
    let mut runs: Vec<Vec<(i32, i32)>> = Vec::new();
    let mut run: Vec<(i32, i32)> = Vec::new();
    for &p in points {
        if run.last() == Some(&p) {
            continue;
        }
        if run.len() >= 2 {
            let (a, b) = (run[run.len() - 2], run[run.len() - 1]);
            let u = (f64::from(a.0 - b.0), f64::from(a.1 - b.1));
            let v = (f64::from(p.0 - b.0), f64::from(p.1 - b.1));
            let cos = (u.0 * v.0 + u.1 * v.1) / ((u.0.hypot(u.1)) * (v.0.hypot(v.1)));
            if cos > 0.5 {
                runs.push(std::mem::replace(&mut run, vec![b]));
            }
        }
        run.push(p);
    }
    if run.len() >= 2 {
        runs.push(run);
    }
    runs
}

/// The "on" pieces of `run` under a dash pattern (the whole run when solid).
fn dashes(run: &[(i32, i32)], dash: Dash) -> Vec<Vec<(i32, i32)>> {
    let pattern = dash.pattern();
    if pattern.is_empty() {
        return vec![run.to_vec()];
    }
    let mut out = Vec::new();
    let (mut k, mut left, mut on) = (0usize, pattern[0], true);
    let mut piece: Vec<(i32, i32)> = vec![run[0]];
    for w in run.windows(2) {
        let (a, b) = (
            (f64::from(w[0].0), f64::from(w[0].1)),
            (f64::from(w[1].0), f64::from(w[1].1)),
        );
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let mut at = 0.0;
        while length - at > left {
            at += left;
            let p = (
                (a.0 + (b.0 - a.0) * at / length).round() as i32,
                (a.1 + (b.1 - a.1) * at / length).round() as i32,
            );
            if on {
                piece.push(p);
                out.push(std::mem::take(&mut piece));
            } else {
                piece = vec![p];
            }
            on = !on;
            k = (k + 1) % pattern.len();
            left = pattern[k];
        }
        left -= length - at;
        if on {
            piece.push(w[1]);
        }
    }
    if on && piece.len() >= 2 {
        out.push(piece);
    }
    out
}

/// Draws `points` (pixels) as a line in `stroke`, broken into smooth runs and dashes.
pub(super) fn stroke_path<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    points: &[(i32, i32)],
    stroke: Stroke,
) -> Result<(), String> {
    for run in smooth_runs(points) {
        for piece in dashes(&run, stroke.dash) {
            root.draw(&PathElement::new(piece, stroke.style()))
                .map_err(|e| e.to_string())?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reversal_splits_the_line_and_a_gentle_turn_does_not() {
        let runs = smooth_runs(&[(0, 0), (10, 0), (20, 5), (20, 100), (21, 0)]);
        assert_eq!(runs.len(), 2, "{runs:?}");
        assert_eq!(runs[0], vec![(0, 0), (10, 0), (20, 5), (20, 100)]);
        assert_eq!(runs[1], vec![(20, 100), (21, 0)]);
    }

    #[test]
    fn dashes_follow_the_pattern_along_the_path() {
        let d = dashes(&[(0, 0), (48, 0)], Dash::Dashed);
        assert_eq!(d, vec![vec![(0, 0), (16, 0)], vec![(24, 0), (40, 0)]]);
    }
}

//! Verdict: what a reader of a run must not miss, in one line (the CLI's result lines, the
//! report's first row and the README's results table all print this).

use std::fmt;

use crate::config::scenario::Scenario;
use crate::report::outcome::Outcome;
use crate::report::summary::Summary;
use crate::report::trace::Trace;

/// A commanded base orientation farther than this from the ground truth is reported [deg]: the
/// controller then believes the robot is somewhere it is not.
pub const GAP_DEG: f64 = 1.0;

/// A measured joint farther than this past its range counts as a cause of a gap [rad]: the
/// physics stopped a joint the controller's model let move on.
pub const JOINT_LIMIT_EXCESS_RAD: f64 = 0.01;

/// At most this many self-contact pairs are named on the line (summary.json lists them all).
const PAIRS_NAMED: usize = 3;

/// Why the commanded base parted from the ground truth, where floatsim knows it.
#[derive(Debug, Clone, PartialEq)]
pub enum Cause {
    /// The links pushed each other, forces the controller's model does not know; with the
    /// stack that keeps them apart (this one with `SCA`) when it lacks `SCA`.
    SelfContact(Option<String>),
    /// The controller's model differs from the physics (its own MJCF or robot, or scaled masses
    /// or inertias).
    ModelError,
    /// A joint went this far past its range [rad]: the physics stopped it, the controller did not.
    JointLimits(f64),
    /// The stack has neither `CMC` nor `CONT`: the controller moves the base as if it were
    /// actuated, which a floating robot cannot do.
    NoMomentumConstraint,
}

/// One thing the reader must not miss.
#[derive(Debug, Clone, PartialEq)]
pub enum Finding {
    /// The robot touched itself.
    SelfContact {
        /// `physical` (the links pushed) or `detect` (no force: they passed through each other).
        mode: String,
        /// First logged time with a contact [s] (None: between logged rows only).
        from_s: Option<f64>,
        /// Time in contact, over the control ticks [s].
        duration_s: f64,
        /// Deepest interpenetration [mm].
        depth_mm: f64,
        /// The body pairs, `A|B`.
        pairs: Vec<String>,
    },
    /// The commanded base orientation parted from the ground truth by more than [`GAP_DEG`].
    Gap {
        /// The largest angle between them [deg].
        max_deg: f64,
        /// First logged time above [`GAP_DEG`] [s].
        from_s: Option<f64>,
        /// What floatsim knows caused it (empty: nothing it knows of).
        causes: Vec<Cause>,
    },
    /// QP levels failed and the controller held still.
    QpFailures {
        /// Control ticks with a failure.
        ticks: u64,
        /// The first one [s].
        first_s: Option<f64>,
    },
    /// The camera did not see the four features and VS was dropped.
    FeaturesLost {
        /// Control ticks without them.
        ticks: u64,
        /// The first one [s].
        first_s: Option<f64>,
        /// When they were last back in view, if the run ended with them in view [s].
        back_s: Option<f64>,
    },
}

/// What happened in a run, worst first; with no finding, the figures that show all was well.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The findings (empty: a clean run).
    pub findings: Vec<Finding>,
    /// The largest angle between commanded and measured base orientation [deg].
    pub max_gap_deg: f64,
    /// The nearest two links came in the physics [mm] (None for a robot without distances).
    pub nearest_links_mm: Option<f64>,
}

impl Verdict {
    /// The verdict of a finished run.
    pub fn of(outcome: &Outcome) -> Verdict {
        Verdict::from_parts(&outcome.summary, &outcome.scenario, &outcome.trace)
    }

    /// The verdict from a run's summary, its parameters and its time series.
    pub fn from_parts(s: &Summary, scenario: &Scenario, trace: &Trace) -> Verdict {
        let mut findings = Vec::new();
        let c = &s.self_collisions;
        if c.ticks > 0 {
            findings.push(Finding::SelfContact {
                mode: c.mode.clone(),
                from_s: first_time(trace, |i| {
                    trace
                        .measured_min_self_distance_mm
                        .get(i)
                        .is_some_and(|d| *d <= 0.0)
                }),
                duration_s: c.ticks as f64 / scenario.control_rate,
                depth_mm: c.max_penetration_mm,
                pairs: c.pairs.clone(),
            });
        }
        let gap = s.max_base_orientation_error_deg;
        // A NaN gap is one the run could not measure: not reported as a gap.
        if gap > GAP_DEG {
            findings.push(Finding::Gap {
                max_deg: gap,
                from_s: first_time(trace, |i| orientation_gap_deg(trace, i) > GAP_DEG),
                causes: causes(s, scenario),
            });
        }
        let first = |prefix: &str| {
            s.events
                .iter()
                .find(|e| e.what.starts_with(prefix))
                .map(|e| e.time_s)
        };
        if s.qp_failures > 0 {
            findings.push(Finding::QpFailures {
                ticks: s.qp_failures,
                first_s: first("QP failed"),
            });
        }
        if s.features_lost_ticks > 0 {
            // Seen again at the end if the last of the listed events says so.
            let back_s = s
                .events
                .iter()
                .rev()
                .find(|e| e.what.starts_with("features"))
                .filter(|e| e.what.starts_with("features back"))
                .map(|e| e.time_s);
            findings.push(Finding::FeaturesLost {
                ticks: s.features_lost_ticks,
                first_s: first("features lost"),
                back_s,
            });
        }
        Verdict {
            findings,
            max_gap_deg: gap,
            nearest_links_mm: s.min_self_distance_mm.measured,
        }
    }

    /// Whether nothing was found.
    pub fn is_clean(&self) -> bool {
        self.findings.is_empty()
    }
}

/// What floatsim knows of why the commanded base parted from the ground truth.
fn causes(s: &Summary, scenario: &Scenario) -> Vec<Cause> {
    let mut out = Vec::new();
    let stack =
        crate::control::stack::Stack::parse(&s.stack, &crate::control::controller::vocabulary())
            .ok();
    let has = |name: &str| {
        stack
            .as_ref()
            .is_some_and(|st| st.constraints.iter().any(|c| c == name))
    };
    if stack.is_some() && !has("CMC") && !has("CONT") {
        out.push(Cause::NoMomentumConstraint);
    }
    if s.self_collisions.ticks > 0 && s.self_collisions.mode == "physical" {
        let with_sca = match &stack {
            Some(st) if !has("SCA") => Some(st.clone().subject_to("SCA").to_string()),
            _ => None,
        };
        out.push(Cause::SelfContact(with_sca));
    }
    if scenario.controller_model().is_some()
        || !scenario.controller_mass_scale.is_identity()
        || !scenario.controller_inertia_scale.is_identity()
    {
        out.push(Cause::ModelError);
    }
    if s.max_joint_limit_excess_rad > JOINT_LIMIT_EXCESS_RAD {
        out.push(Cause::JointLimits(s.max_joint_limit_excess_rad));
    }
    out
}

/// The first logged time at which `hit(row)` holds.
fn first_time(trace: &Trace, hit: impl Fn(usize) -> bool) -> Option<f64> {
    (0..trace.len()).find(|&i| hit(i)).map(|i| trace.time[i])
}

/// The angle between the commanded and the measured base orientation at logged row `i` [deg].
fn orientation_gap_deg(trace: &Trace, i: usize) -> f64 {
    let dot: f64 = (0..4)
        .map(|k| {
            let c = trace.commanded_base_quat[k]
                .get(i)
                .copied()
                .unwrap_or(f64::NAN);
            let m = trace.measured_base_quat[k]
                .get(i)
                .copied()
                .unwrap_or(f64::NAN);
            c * m
        })
        .sum();
    (2.0 * dot.abs().min(1.0).acos()).to_degrees()
}

/// `{before}{t} s`, or nothing without a time.
fn at(t: Option<f64>, before: &str) -> String {
    t.map_or(String::new(), |t| format!("{before}{t:.1} s"))
}

impl fmt::Display for Cause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Cause::SelfContact(with_sca) => {
                f.write_str(
                    "the self-contacts pushed the links, forces the controller's model does not know",
                )?;
                match with_sca {
                    Some(stack) => write!(f, " (SCA keeps the links apart: --stack \"{stack}\")"),
                    None => Ok(()),
                }
            }
            Cause::ModelError => f.write_str("the controller's model differs from the physics"),
            Cause::JointLimits(rad) => write!(
                f,
                "a joint went {rad:.3} rad past its range, where the physics stopped it"
            ),
            Cause::NoMomentumConstraint => f.write_str(
                "the stack has no CMC, so the controller moves the base as if it were actuated",
            ),
        }
    }
}

impl fmt::Display for Finding {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Finding::SelfContact {
                mode,
                from_s,
                duration_s,
                depth_mm,
                pairs,
            } => {
                let how = if mode == "physical" {
                    "physical: they pushed each other"
                } else {
                    "detect: no force, they passed through each other"
                };
                let named = pairs.iter().take(PAIRS_NAMED).cloned().collect::<Vec<_>>();
                let more = pairs.len().saturating_sub(PAIRS_NAMED);
                write!(
                    f,
                    "⚠ self-contact{} for {duration_s:.1} s, links up to {depth_mm:.1} mm into each other ({how}), {} pair{}: {}{}",
                    at(*from_s, " from "),
                    pairs.len(),
                    if pairs.len() == 1 { "" } else { "s" },
                    named.join(", "),
                    if more > 0 { format!(" and {more} more") } else { String::new() }
                )
            }
            Finding::Gap {
                max_deg,
                from_s,
                causes,
            } => {
                write!(
                    f,
                    "⚠ commanded base up to {max_deg:.1}° from the ground truth (above {GAP_DEG}°{}): ",
                    at(*from_s, " from ")
                )?;
                if causes.is_empty() {
                    f.write_str("no cause floatsim knows of")
                } else {
                    let causes: Vec<String> = causes.iter().map(|c| c.to_string()).collect();
                    f.write_str(&causes.join("; "))
                }
            }
            Finding::QpFailures { ticks, first_s } => write!(
                f,
                "⚠ QP failed at {ticks} control tick{}{} (held still)",
                if *ticks == 1 { "" } else { "s" },
                at(*first_s, ", the first at ")
            ),
            Finding::FeaturesLost {
                ticks,
                first_s,
                back_s,
            } => write!(
                f,
                "⚠ features lost for {ticks} control tick{}{}{} (VS dropped while lost)",
                if *ticks == 1 { "" } else { "s" },
                at(*first_s, ", the first at "),
                at(*back_s, ", in view again from ")
            ),
        }
    }
}

impl fmt::Display for Verdict {
    /// `⚠ self-contact …; ⚠ commanded base …` worst first, or, for a clean run, the figures
    /// that show it: no self-contact (the nearest links) and the commanded base's gap.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_clean() {
            let nearest = self
                .nearest_links_mm
                .filter(|d| d.is_finite())
                .map_or(String::new(), |d| {
                    format!(", nearest links {d:.1} mm apart")
                });
            // NaN: a state the run could not measure (summary.json shows null).
            if self.max_gap_deg.is_nan() {
                return write!(
                    f,
                    "no self-contact{nearest}; commanded vs ground-truth base not measured"
                );
            }
            return write!(
                f,
                "no self-contact{nearest}; commanded base within {:.2}° of the ground truth",
                self.max_gap_deg
            );
        }
        let parts: Vec<String> = self.findings.iter().map(|x| x.to_string()).collect();
        f.write_str(&parts.join("; "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::summary::{Event, SummaryBuilder};

    fn clean() -> Summary {
        let mut s = SummaryBuilder::new("(VS / P) << (CMC + JOINTS)".into()).finish();
        s.self_collisions.mode = "physical".into();
        s.max_base_orientation_error_deg = 0.25;
        s.min_self_distance_mm.measured = Some(20.04);
        s
    }

    fn line(s: &Summary, scenario: &Scenario) -> String {
        Verdict::from_parts(s, scenario, &Trace::default()).to_string()
    }

    #[test]
    fn a_clean_run_states_the_figures_that_show_it() {
        assert_eq!(
            line(&clean(), &Scenario::default()),
            "no self-contact, nearest links 20.0 mm apart; commanded base within 0.25° of the ground truth"
        );
    }

    #[test]
    fn a_gap_the_run_could_not_measure_is_not_a_figure() {
        let mut s = clean();
        s.max_base_orientation_error_deg = f64::NAN;
        s.min_self_distance_mm.measured = None;
        assert_eq!(
            line(&s, &Scenario::default()),
            "no self-contact; commanded vs ground-truth base not measured"
        );
    }

    #[test]
    fn pushing_links_name_the_contact_and_the_gap_they_caused() {
        let mut s = clean();
        s.self_collisions.ticks = 56_200;
        s.self_collisions.max_penetration_mm = 3.04;
        s.self_collisions.pairs = ["A|B", "C|D", "E|F", "G|H", "I|J"]
            .map(String::from)
            .to_vec();
        s.max_base_orientation_error_deg = 10.83;
        assert_eq!(
            line(&s, &Scenario::default()),
            "⚠ self-contact for 56.2 s, links up to 3.0 mm into each other (physical: they pushed each other), 5 pairs: A|B, C|D, E|F and 2 more; \
             ⚠ commanded base up to 10.8° from the ground truth (above 1°): the self-contacts pushed the links, forces the controller's model does not know \
             (SCA keeps the links apart: --stack \"(VS / P) << (CMC + JOINTS + SCA)\")"
        );
    }

    #[test]
    fn a_gap_names_every_cause_floatsim_knows() {
        let mut s = clean();
        s.stack = "VS << JOINTS".into();
        s.max_base_orientation_error_deg = 180.0;
        s.max_joint_limit_excess_rad = 0.05;
        let scenario = Scenario {
            controller_mass_scale: crate::config::scenario::GroupScale {
                legs: 1.2,
                ..Default::default()
            },
            ..Scenario::default()
        };
        assert_eq!(
            line(&s, &scenario),
            "⚠ commanded base up to 180.0° from the ground truth (above 1°): the stack has no CMC, so the controller moves the base as if it were actuated; \
             the controller's model differs from the physics; a joint went 0.050 rad past its range, where the physics stopped it"
        );
        s.stack = "(VS / P) << (CMC + JOINTS)".into();
        s.max_joint_limit_excess_rad = 0.0;
        assert!(line(&s, &Scenario::default()).ends_with(": no cause floatsim knows of"));
    }

    #[test]
    fn interpenetration_without_force_says_so() {
        let mut s = clean();
        s.self_collisions.mode = "detect".into();
        s.self_collisions.ticks = 1;
        s.self_collisions.max_penetration_mm = 81.07;
        s.self_collisions.pairs = vec!["LFoot|RFoot".into()];
        assert_eq!(
            line(&s, &Scenario::default()),
            "⚠ self-contact for 0.0 s, links up to 81.1 mm into each other (detect: no force, they passed through each other), 1 pair: LFoot|RFoot"
        );
    }

    #[test]
    fn faults_are_counted_with_their_first_time() {
        let mut s = clean();
        s.qp_failures = 3;
        s.features_lost_ticks = 1;
        s.events = vec![
            Event {
                time_s: 0.5,
                what: "features lost".into(),
            },
            Event {
                time_s: 1.3,
                what: "QP failed at level 1: x; holding".into(),
            },
            Event {
                time_s: 1.7,
                what: "features back: visual servoing resumes".into(),
            },
        ];
        assert_eq!(
            line(&s, &Scenario::default()),
            "⚠ QP failed at 3 control ticks, the first at 1.3 s (held still); ⚠ features lost for 1 control tick, the first at 0.5 s, in view again from 1.7 s (VS dropped while lost)"
        );
    }

    #[test]
    fn first_times_come_from_the_logged_rows() {
        let mut trace = Trace::default();
        let identity = [1.0, 0.0, 0.0, 0.0];
        let turned = [
            (1f64.to_radians()).cos(),
            0.0,
            0.0,
            (1f64.to_radians()).sin(),
        ];
        for (i, (d, q)) in [(5.0, identity), (-0.5, identity), (-1.0, turned)]
            .iter()
            .enumerate()
        {
            trace.time.push(i as f64 * 0.1);
            trace.measured_min_self_distance_mm.push(*d);
            for k in 0..4 {
                trace.commanded_base_quat[k].push(identity[k]);
                trace.measured_base_quat[k].push(q[k]);
            }
        }
        let mut s = clean();
        s.self_collisions.ticks = 200;
        s.self_collisions.pairs = vec!["A|B".into()];
        s.max_base_orientation_error_deg = 2.0;
        let v = Verdict::from_parts(&s, &Scenario::default(), &trace).to_string();
        assert!(v.starts_with("⚠ self-contact from 0.1 s for 0.2 s"), "{v}");
        assert!(v.contains("(above 1° from 0.2 s)"), "{v}");
    }
}

//! The stages of a turn: the aims, one after the other, that the guide's cycles take the base
//! to, each at a posture (the nominal, or the loop posture), each re-planned cycle by cycle from
//! the measured attitude. A turn at one posture is one stage (the guide plans its loops'
//! turns with [`davenport`]'s angles); an oblique turn is split into yaw, pitch and yaw
//! ([`stages_of`]), at the nominal posture, the loop posture and the nominal.

use nalgebra::{Unit, UnitQuaternion, Vector3};

use crate::reorient::plan::TurnPlan;

/// The stages (posture, aim) of a turn from `r0` to `target` under `plan`, its main loop turning
/// the base about `rotation` (base frame): one at the nominal posture; one at the loop
/// posture; yaw, pitch and yaw ([`yaw_pitch_yaw`]) at the nominal, the loop posture
/// and the nominal.
pub fn stages_of(
    plan: TurnPlan,
    r0: &UnitQuaternion<f64>,
    target: &UnitQuaternion<f64>,
    rotation: &Vector3<f64>,
) -> Vec<(usize, UnitQuaternion<f64>)> {
    match plan {
        TurnPlan::Nominal => vec![(0, *target)],
        TurnPlan::AtPosture => vec![(1, *target)],
        TurnPlan::YawPitchYaw | TurnPlan::LongYawFirst => {
            let split = if plan == TurnPlan::YawPitchYaw {
                Split::Standard
            } else {
                Split::LongerYawFirst
            };
            let (yaw, pitch) = yaws_and_pitch(r0, target, rotation, split);
            vec![(0, r0 * yaw), (1, r0 * yaw * pitch), (0, *target)]
        }
    }
}

/// Which of the two ways a turn splits into yaw, pitch and yaw ([`yaws_and_pitch`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// The z-y-z angles, the pitch in [0, π].
    Standard,
    /// The way with the least yaw in all, and of two as long (a half turn), the one with the
    /// longer yaw first (its cycles, at full amplitude, measure the loop's axis for the pitch
    /// and the short yaw after it).
    LongerYawFirst,
}

/// The first yaw and the pitch of the turn from `r0` to `target` split into yaw, pitch and yaw
/// (base frame), the yaws about the hip loop's own axis `u` (`rotation`, base frame: it leans
/// about 10° from the base's z): the angles of the turn in a frame whose z is `u` (`Q z = u`),
/// so that `E = R(u, α) R(Q y, β) R(u, γ)`, and the yaws leave nothing off their axis.
pub fn yaws_and_pitch(
    r0: &UnitQuaternion<f64>,
    target: &UnitQuaternion<f64>,
    rotation: &Vector3<f64>,
    split: Split,
) -> (UnitQuaternion<f64>, UnitQuaternion<f64>) {
    let u = rotation
        .try_normalize(1e-9)
        .map_or(Vector3::z(), |u| if u.z < 0.0 { -u } else { u });
    let q = UnitQuaternion::rotation_between(&Vector3::z(), &u)
        .unwrap_or_else(UnitQuaternion::identity);
    let (a, b, c) = yaw_pitch_yaw(&(q.inverse() * r0.inverse() * target * q));
    // The other way: (α + π, −β, γ + π).
    let pi = std::f64::consts::PI;
    let other = (wrap(a + pi), -b, wrap(c + pi));
    // The way with less yaw in all; of two as long, the one whose first yaw is the longer.
    let (yaw, yaw_other) = (a.abs() + c.abs(), other.0.abs() + other.2.abs());
    let first_longer = if (yaw - yaw_other).abs() < 1e-3 {
        a.abs() >= c.abs()
    } else {
        yaw < yaw_other
    };
    let (alpha, beta) = match split {
        Split::LongerYawFirst if !first_longer => (other.0, other.1),
        _ => (a, b),
    };
    let yaw = q * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), alpha) * q.inverse();
    let pitch = q * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), beta) * q.inverse();
    (yaw, pitch)
}

/// The angles `[θ1, θ2, θ3]` with `e = R(a, θ1) R(b, θ2) R(a, θ3)` (Davenport's generalisation
/// of Euler's angles to axes that need not be square: `a`, `b` unit, not parallel), both
/// solutions, θ2 ≥ 0 first, θ1 and θ3 in (−π, π]; None when `b` is too near `a` for `e`.
/// From `e a = R(a, θ1) R(b, θ2) a`: its part along `a` fixes θ2, the angle about `a` between
/// `R(b, θ2) a` and `e a` fixes θ1, and what is left is θ3.
pub fn davenport(
    e: &UnitQuaternion<f64>,
    a: &Unit<Vector3<f64>>,
    b: &Unit<Vector3<f64>>,
) -> Option<[[f64; 3]; 2]> {
    let c = a.dot(b);
    if 1.0 - c * c < 1e-9 {
        return None;
    }
    let v = e * a.into_inner();
    let cos2 = (a.dot(&v) - c * c) / (1.0 - c * c);
    if cos2.abs() > 1.0 + 1e-9 {
        return None;
    }
    let theta2 = cos2.clamp(-1.0, 1.0).acos();
    let about_a = |x: &Vector3<f64>| x - a.dot(x) * a.into_inner();
    let solve = |t2: f64| {
        let rb = UnitQuaternion::from_axis_angle(b, t2);
        let w = rb * a.into_inner();
        let (wp, vp) = (about_a(&w), about_a(&v));
        let t1 = a.dot(&wp.cross(&vp)).atan2(wp.dot(&vp));
        let q3 = (UnitQuaternion::from_axis_angle(a, t1) * rb).inverse() * e;
        let t3 = wrap(2.0 * a.dot(&q3.imag()).atan2(q3.w));
        [t1, t2, t3]
    };
    Some([solve(theta2), solve(-theta2)])
}

/// `x` wrapped into (−π, π].
fn wrap(x: f64) -> f64 {
    let t = x.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

/// The z-y-z angles (α, β, γ) of `e`: `e = R_z(α) R_y(β) R_z(γ)`, β ∈ [0, π] [rad].
pub fn yaw_pitch_yaw(e: &UnitQuaternion<f64>) -> (f64, f64, f64) {
    let m = e.to_rotation_matrix();
    let m = m.matrix();
    let beta = m[(2, 2)].clamp(-1.0, 1.0).acos();
    if beta.sin().abs() < 1e-9 {
        // About z alone (or a half turn about a horizontal axis): all of it in α.
        return (m[(1, 0)].atan2(m[(0, 0)]), beta, 0.0);
    }
    (
        m[(1, 2)].atan2(m[(0, 2)]),
        beta,
        m[(2, 1)].atan2(-m[(2, 0)]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_half_turn_about_the_vertical_splits_into_its_long_yaw_a_pitch_of_twice_the_lean_and_a_short_yaw(
    ) {
        // The hip loop's yaw leans 10.6° toward the base's x (its rotation points down).
        let lean = 10.6f64.to_radians();
        let u = Vector3::new(lean.sin(), 0.0, -lean.cos());
        let r0 = UnitQuaternion::identity();
        let target = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI);
        let (yaw, pitch) = yaws_and_pitch(&r0, &target, &u, Split::LongerYawFirst);
        let last = (yaw * pitch).inverse() * target;
        assert!(
            yaw.scaled_axis().cross(&u).norm() < 1e-9,
            "about the loop's axis"
        );
        assert!(
            last.scaled_axis().cross(&u).norm() < 1e-9,
            "about the loop's axis"
        );
        assert!(yaw.angle() > last.angle(), "the longer first");
        assert!((yaw.angle() + last.angle() - std::f64::consts::PI).abs() < 1e-9);
        assert!(
            (pitch.angle() - 2.0 * lean).abs() < 1e-9,
            "{}",
            pitch.angle().to_degrees()
        );
        assert!(
            pitch.scaled_axis().dot(&u).abs() < 1e-9,
            "square to the yaws"
        );
        // The standard split turns the short yaw first.
        let (short, _) = yaws_and_pitch(&r0, &target, &u, Split::Standard);
        assert!((short.angle() - last.angle()).abs() < 1e-9);
    }

    #[test]
    fn the_yaw_pitch_yaw_angles_compose_back_to_the_turn() {
        let n = Vector3::new(1.0, 1.0, 1.0).normalize();
        let e =
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(n), 150f64.to_radians());
        let (a, b, c) = yaw_pitch_yaw(&e);
        let back = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), a)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), b)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), c);
        assert!(back.angle_to(&e) < 1e-9, "{a} {b} {c}");
        // The pitch is the tilt of the base's z: 104° here.
        assert!((b.to_degrees() - 104.1).abs() < 0.1, "{}", b.to_degrees());
    }

    #[test]
    fn davenports_angles_compose_back_to_the_turn_about_axes_that_are_not_square() {
        // The half turn about z with a yaw loop leaning 10.6° toward x and a pitch loop leaning
        // 15° toward z: the pitch between the two yaws is twice the lean.
        let lean = 10.6f64.to_radians();
        let a = Unit::new_normalize(Vector3::new(lean.sin(), 0.0, lean.cos()));
        let b = Unit::new_normalize(Vector3::new(0.0, 1.0, 15f64.to_radians().tan()));
        let rot = |u: &Unit<Vector3<f64>>, t: f64| UnitQuaternion::from_axis_angle(u, t);
        for e in [
            rot(&Vector3::z_axis(), std::f64::consts::PI),
            rot(&Vector3::x_axis(), 1.2),
            rot(&Unit::new_normalize(Vector3::new(1.0, -2.0, 0.5)), 0.3),
        ] {
            let both = davenport(&e, &a, &b).expect("angles");
            for [t1, t2, t3] in both {
                let back = rot(&a, t1) * rot(&b, t2) * rot(&a, t3);
                assert!(back.angle_to(&e) < 1e-9, "{t1} {t2} {t3}");
            }
            assert!(both[0][1] >= 0.0 && both[1][1] <= 0.0);
        }
        let [_, t2, _] =
            davenport(&rot(&Vector3::z_axis(), std::f64::consts::PI), &a, &b).unwrap()[0];
        let square = (b.into_inner() - b.dot(&a) * a.into_inner()).norm();
        assert!(
            (t2 - 2.0 * lean / square).abs() < 0.02,
            "{}",
            t2.to_degrees()
        );
        // Parallel axes: none.
        assert!(davenport(&e_any(), &a, &a).is_none());
    }

    fn e_any() -> UnitQuaternion<f64> {
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.4)
    }
}

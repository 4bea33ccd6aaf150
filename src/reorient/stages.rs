//! The stages of a turn: the aims, one after the other, that the guide's cycles take the base
//! to, each at a posture (the nominal, or the loop posture), each re-planned cycle by cycle from
//! the measured attitude. A turn about the main loop's own axis is one stage; a loop that leans
//! off the turn's axis is played conjugated ([`waypoints`]); an oblique turn is split into yaw,
//! pitch and yaw ([`stages_of`]).

use nalgebra::{UnitQuaternion, Vector3};

use crate::reorient::plan::TurnPlan;

/// A loop whose axis is further than this from the turn's [deg] is played conjugated (see
/// [`waypoints`]).
const CONJUGATE_FROM_DEG: f64 = 10.0;

/// The aims of a turn from the measured attitude `r` to `aim` whose main loop turns the base
/// about `rotation` (base frame): `aim` alone when the loop's axis is the turn's (within
/// [`CONJUGATE_FROM_DEG`]); otherwise the loop is played conjugated. With `C` the rotation
/// that takes the loop's axis `u` onto the turn's `n` (about `u × n`, base frame), the turn
/// `R(n, θ) = C R(u, θ) C⁻¹`: the base first turns by `C` (about an axis square to the loop's,
/// taken by the other loops, a pitch for a roll loop that leans toward the vertical), then by
/// `θ` about `u` (the loop), then by `C⁻¹`: the aims `r C`, `aim C` and `aim`.
pub fn waypoints(
    r: &UnitQuaternion<f64>,
    aim: &UnitQuaternion<f64>,
    rotation: &Vector3<f64>,
) -> Vec<UnitQuaternion<f64>> {
    let e = r.inverse() * (aim * r.inverse()).scaled_axis();
    let (Some(n), Some(u)) = (e.try_normalize(1e-9), rotation.try_normalize(1e-9)) else {
        return vec![*aim];
    };
    let u = if u.dot(&n) < 0.0 { -u } else { u };
    let angle = u.angle(&n);
    if angle.to_degrees() < CONJUGATE_FROM_DEG {
        return vec![*aim];
    }
    let c = UnitQuaternion::rotation_between(&u, &n).unwrap_or_else(UnitQuaternion::identity);
    vec![r * c, aim * c, *aim]
}

/// The stages (posture, aim) of a turn from `r0` to `target` under `plan`, its main loop turning
/// the base about `rotation` (base frame): one at the nominal posture; at the loop posture,
/// its [`waypoints`]; yaw, pitch and yaw ([`yaw_pitch_yaw`]) at the nominal, the loop posture
/// and the nominal.
pub fn stages_of(
    plan: TurnPlan,
    r0: &UnitQuaternion<f64>,
    target: &UnitQuaternion<f64>,
    rotation: &Vector3<f64>,
) -> Vec<(usize, UnitQuaternion<f64>)> {
    match plan {
        TurnPlan::Nominal => vec![(0, *target)],
        TurnPlan::AtPosture => waypoints(r0, target, rotation)
            .into_iter()
            .map(|a| (1, a))
            .collect(),
        TurnPlan::YawPitchYaw => {
            // The yaws about the hip loop's own axis `u` (it leans about 10° from the base's
            // z): the angles of the turn in a frame whose z is `u` (`Q z = u`), so that
            // `E = R(u, α) R(Q y, β) R(u, γ)`, and the yaws leave nothing off their axis.
            let u =
                rotation
                    .try_normalize(1e-9)
                    .map_or(Vector3::z(), |u| if u.z < 0.0 { -u } else { u });
            let q = UnitQuaternion::rotation_between(&Vector3::z(), &u)
                .unwrap_or_else(UnitQuaternion::identity);
            let (alpha, beta, _) = yaw_pitch_yaw(&(q.inverse() * r0.inverse() * target * q));
            let yaw = q * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), alpha) * q.inverse();
            let pitch = q * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), beta) * q.inverse();
            vec![(0, r0 * yaw), (1, r0 * yaw * pitch), (0, *target)]
        }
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
    fn a_leaning_loop_is_played_between_two_turns_that_undo_each_other() {
        // A roll loop leaning 30° toward −z: the middle stage turns about it, the first and the
        // last undo each other, and the three make the roll.
        let r = UnitQuaternion::identity();
        let aim = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 90f64.to_radians());
        let u = Vector3::new(30f64.to_radians().cos(), 0.0, -30f64.to_radians().sin());
        let w = waypoints(&r, &aim, &u);
        assert_eq!(w.len(), 3);
        let (first, middle, last) = (w[0], w[1], w[2]);
        let loop_turn = (first.inverse() * middle).scaled_axis();
        assert!(
            loop_turn.normalize().cross(&u).norm() < 1e-9,
            "{loop_turn:?}"
        );
        assert!((loop_turn.norm().to_degrees() - 90.0).abs() < 1e-9);
        assert!((middle.inverse() * last).angle_to(&first.inverse()) < 1e-9);
        assert!(last.angle_to(&aim) < 1e-12);
        // The first turns about an axis square to the loop's (a pitch).
        let c = first.scaled_axis();
        assert!(c.dot(&u).abs() < 1e-9 && (c.norm().to_degrees() - 30.0).abs() < 1e-9);
        // A loop along the turn: one stage.
        assert_eq!(waypoints(&r, &aim, &Vector3::x()).len(), 1);
    }
}

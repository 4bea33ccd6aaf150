//! Range checks of a loaded model: every number finite and within what a robot can be.

use super::Model;
use crate::mujoco::ids::ObjectKind;

/// The largest length of a model [m]: positions, sizes, keyframe coordinates. Beyond it, double
/// precision no longer resolves a robot's millimetres.
pub const MAX_LENGTH_M: f64 = 1e4;
/// The largest mass of a body [kg].
pub const MAX_MASS_KG: f64 = 1e6;
/// The largest inertia or armature [kg·m²].
pub const MAX_INERTIA: f64 = 1e9;
/// No bound but finiteness.
const FINITE: f64 = f64::MAX;

/// One checked array of a kind of object: (field, array, stride, largest magnitude, unit).
type Field = (&'static str, *const f64, usize, f64, &'static str);

impl Model {
    /// The first number of the model that is not finite or beyond its range, as "body 'X' pos
    /// = [1e30, 0, 0] is out of range: valid |value| ≤ 10000 m". MuJoCo 2.2 reads `nan`, `inf`
    /// and absurd magnitudes in an MJCF without a word, and they would surface only as wrong
    /// numbers later (a robot 10³⁰ m away "cannot see its goal").
    pub fn first_out_of_range(&self) -> Option<String> {
        for (kind, count, fields) in self.checked_fields() {
            for (field, ptr, stride, limit, unit) in fields {
                let values = self.array(ptr, count * stride);
                if let Some(k) = values.iter().position(|v| !(v.abs() <= limit)) {
                    return Some(self.out_of_range(kind, field, values, k, stride, limit, unit));
                }
            }
        }
        let opt = &self.raw().opt;
        if !opt.timestep.is_finite() || opt.gravity.iter().any(|v| !v.is_finite()) {
            return Some(format!(
                "option timestep = {}, gravity = {:?} is not finite",
                opt.timestep, opt.gravity
            ));
        }
        None
    }

    /// The arrays [`first_out_of_range`](Model::first_out_of_range) scans, in the order it
    /// reports them, each kind with its object count.
    fn checked_fields(&self) -> Vec<(ObjectKind, usize, Vec<Field>)> {
        let m = self.raw();
        let nq = self.nq();
        vec![
            (
                ObjectKind::Body,
                self.nbody(),
                vec![
                    ("pos", m.body_pos, 3, MAX_LENGTH_M, "m"),
                    ("quat", m.body_quat, 4, FINITE, ""),
                    ("ipos", m.body_ipos, 3, MAX_LENGTH_M, "m"),
                    ("iquat", m.body_iquat, 4, FINITE, ""),
                    ("mass", m.body_mass, 1, MAX_MASS_KG, "kg"),
                    ("inertia", m.body_inertia, 3, MAX_INERTIA, "kg·m²"),
                ],
            ),
            (
                ObjectKind::Joint,
                self.njnt(),
                vec![
                    ("pos", m.jnt_pos, 3, MAX_LENGTH_M, "m"),
                    ("axis", m.jnt_axis, 3, FINITE, ""),
                    ("range", m.jnt_range, 2, FINITE, ""),
                    ("stiffness", m.jnt_stiffness, 1, FINITE, ""),
                ],
            ),
            (
                ObjectKind::Geom,
                self.ngeom(),
                vec![
                    ("pos", m.geom_pos, 3, MAX_LENGTH_M, "m"),
                    ("quat", m.geom_quat, 4, FINITE, ""),
                    ("size", m.geom_size, 3, MAX_LENGTH_M, "m"),
                ],
            ),
            (
                ObjectKind::Site,
                self.nsite(),
                vec![("pos", m.site_pos, 3, MAX_LENGTH_M, "m")],
            ),
            (
                ObjectKind::Camera,
                self.ncam(),
                vec![
                    ("pos", m.cam_pos, 3, MAX_LENGTH_M, "m"),
                    ("quat", m.cam_quat, 4, FINITE, ""),
                    ("fovy", m.cam_fovy, 1, FINITE, ""),
                ],
            ),
            (
                ObjectKind::Actuator,
                self.nu(),
                vec![
                    ("gainprm", m.actuator_gainprm, 10, FINITE, ""),
                    ("biasprm", m.actuator_biasprm, 10, FINITE, ""),
                    ("ctrlrange", m.actuator_ctrlrange, 2, FINITE, ""),
                ],
            ),
            (
                ObjectKind::Key,
                self.nkey(),
                vec![("qpos", m.key_qpos, nq, MAX_LENGTH_M, "m or rad")],
            ),
            (
                ObjectKind::Joint,
                self.nv(),
                vec![(
                    "armature (per dof)",
                    m.dof_armature,
                    1,
                    MAX_INERTIA,
                    "kg·m²",
                )],
            ),
        ]
    }

    /// The message for `values[k]`, the first bad number of `field`: the object's row of values
    /// and why it is rejected.
    #[allow(clippy::too_many_arguments)]
    fn out_of_range(
        &self,
        kind: ObjectKind,
        field: &str,
        values: &[f64],
        k: usize,
        stride: usize,
        limit: f64,
        unit: &str,
    ) -> String {
        let i = k / stride;
        // Armature is per dof: name the joint that owns the dof.
        let (index, shown_kind) = if field.starts_with("armature") {
            let j = self.array(self.raw().dof_jntid, self.nv())[i].max(0) as usize;
            (j, ObjectKind::Joint)
        } else {
            (i, kind)
        };
        let row = &values[i * stride..(i + 1) * stride];
        let why = if !values[k].is_finite() {
            "is not finite".to_string()
        } else {
            format!("is out of range: valid |value| ≤ {limit:e} {unit}")
        };
        format!(
            "{} '{}' {field} = {row:?} {why}",
            shown_kind.word(),
            self.name_of(shown_kind, index)
        )
    }
}

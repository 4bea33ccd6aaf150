//! CollisionSkip: MuJoCo's collision pass only on the physics steps where a contact can occur.
//!
//! With contacts that push (`physical`), RK4 runs the collision pass in each of its four
//! stages, at the state X₀ and at X₁ = X₀ ⊕ h/2·v₀, X₂ = X₀ ⊕ h/2·v₁, X₃ = X₀ ⊕ h·v₂ (v_i the
//! stage velocities). Most steps no pair of links is near, and the ground truth already knows
//! the exact nearest distance d at X₀. A point of geom g moves, on the way from X₀ to any stage,
//! at most `h · Σ_dofs u_i · lever_i(g)`: `lever_i(g)` bounds the distance from dof i's axis to
//! any point of g whatever the posture (sums of the kinematic chain's offsets, `rbound`), and
//! `u_i = |v₀_i| + h/2 · (2 |q̈_i| + ACCELERATION_FLOOR)` bounds the stage velocity, with q̈ the
//! last step's last-stage acceleration. The base's linear velocity moves every point alike and
//! cancels from every distance. When `d − margin − SLACK` exceeds twice the largest such
//! displacement, no stage can find a contact, and the step runs on the model's
//! [`CollisionFreeTwin`], which gives the same state bit for bit
//! (`tests/collision_skip_is_bit_identical.rs` compares whole time series with contacts).

use std::sync::Arc;

use crate::mujoco::{BodyId, CollisionFreeTwin, Data, GeomId, JointId, JointType, Model, ObjectId};

/// Distance [m] kept in reserve beyond the motion bound and the margins: it covers MuJoCo's
/// collision tolerances and any acceleration beyond the allowance.
pub const SLACK: f64 = 1e-3;

/// Acceleration allowed per dof [rad/s², m/s²] on top of twice the last one: a servo command
/// changes the acceleration within a step, a joint limit can switch on.
pub const ACCELERATION_FLOOR: f64 = 100.0;

/// How many physics steps ran MuJoCo's collision pass, and how many left it out.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct CollisionSteps {
    /// Steps with the collision pass.
    pub full: u64,
    /// Steps without it (no contact possible).
    pub skipped: u64,
}

/// Decides, step by step, whether MuJoCo's collision pass can be left out.
pub struct CollisionSkip {
    /// None: every step collides (contacts off anyway, or a contact the distances miss).
    twin: Option<CollisionFreeTwin>,
    /// Per robot collision geom, its dofs and their levers [m].
    levers: Vec<Vec<(usize, f64)>>,
    /// The largest distance at which MuJoCo reports a contact [m].
    margin: f64,
    timestep: f64,
    every_step: bool,
    /// This step's stage-velocity bound per dof (scratch, length nv).
    speeds: Vec<f64>,
    steps: CollisionSteps,
    /// The step begun by [`CollisionSkip::forward`]: whether it leaves the collision pass
    /// out, and the state (time, qpos, qvel) its forward pass was computed at.
    begun: Option<bool>,
    begun_at: Vec<f64>,
}

impl CollisionSkip {
    /// For the physics `model` of the robot rooted at `base`: skipping is possible when its
    /// contacts push and every geom MuJoCo may collide is on the robot (the ground truth's
    /// distances cover robot pairs only).
    pub fn new(model: &Arc<Model>, base: BodyId) -> Self {
        let ngeom = model.ngeom();
        let geom = |g: usize| -> GeomId { model.checked(g).expect("index below ngeom") };
        let mut candidates: Vec<GeomId> = (0..ngeom)
            .map(geom)
            .filter(|&g| model.geom_collides(g))
            .collect();
        for (a, b) in model.explicit_pairs() {
            candidates.extend([a, b]);
        }
        candidates.sort_by_key(|g| g.index());
        candidates.dedup();
        let on_robot = candidates
            .iter()
            .all(|&g| model.body_root(model.geom_body(g)) == base);
        let margin = candidates
            .iter()
            .map(|&g| 2.0 * model.geom_margin(g))
            .chain(model.pair_margins().iter().copied())
            .chain(model.override_margin())
            .fold(0.0, f64::max);
        let twin = (crate::scene::contacts_can_push(model) && on_robot)
            .then(|| CollisionFreeTwin::of(model));
        CollisionSkip {
            levers: candidates.iter().map(|&g| levers(model, g)).collect(),
            twin,
            margin,
            timestep: model.timestep(),
            every_step: false,
            speeds: vec![0.0; model.nv()],
            steps: CollisionSteps::default(),
            begun: None,
            begun_at: Vec::with_capacity(1 + model.nq() + model.nv()),
        }
    }

    /// Runs the collision pass at every step (the reference the skip is tested against).
    pub fn every_step(&mut self) {
        self.every_step = true;
    }

    /// Whether a step may leave the collision pass out (so a distance is worth computing).
    pub fn can_skip(&self) -> bool {
        self.twin.is_some() && !self.every_step
    }

    /// The steps so far, with and without the collision pass.
    pub fn steps(&self) -> CollisionSteps {
        self.steps
    }

    /// One `mj_step` of `physics`, without the collision pass when `nearest` (a bound from
    /// below on every pair's distance at this state [m], None if unknown) rules out a contact.
    pub fn step(&mut self, physics: &mut Data, nearest: Option<f64>) {
        self.begin(physics);
        self.forward(physics, nearest);
        self.finish(physics);
    }

    /// The start of a step at this state: checks it and places the links (`mj_kinematics`),
    /// so that their distances can be measured for [`CollisionSkip::forward`].
    pub fn begin(&mut self, physics: &mut Data) {
        physics.begin_step();
    }

    /// The step's forward pass up to the velocity stage at this state (after
    /// [`CollisionSkip::begin`]), without the collision pass when `nearest` (a bound from below
    /// on every pair's distance at this state [m], None if unknown) rules out a contact: every
    /// quantity of MuJoCo's forward pass that depends on positions and velocities only is
    /// then current (bodies, CoM, `cvel`, cameras), before the controller sets `ctrl`.
    pub fn forward(&mut self, physics: &mut Data, nearest: Option<f64>) {
        let clear = self.can_skip()
            && nearest.is_some_and(|d| d - self.margin - SLACK > 2.0 * self.reach(physics));
        let twin = self.twin.as_ref().filter(|_| clear);
        physics.forward_to_velocity(twin);
        self.begun = Some(clear);
        state_of(physics, &mut self.begun_at);
    }

    /// The end of the step begun by [`CollisionSkip::forward`], under the `ctrl` set since:
    /// the same `mj_step` bit for bit. A state changed since, or no step begun, gets a whole
    /// `mj_step`.
    pub fn finish(&mut self, physics: &mut Data) {
        let begun = self.begun.take();
        let unchanged = {
            let (t, q, v) = (physics.time(), physics.qpos(), physics.qvel());
            let at = &self.begun_at;
            at.len() == 1 + q.len() + v.len()
                && at[0].to_bits() == t.to_bits()
                && same_bits(&at[1..1 + q.len()], q)
                && same_bits(&at[1 + q.len()..], v)
        };
        match begun.filter(|_| unchanged) {
            Some(clear) => {
                physics.finish_step(self.twin.as_ref().filter(|_| clear));
                if clear {
                    self.steps.skipped += 1;
                } else {
                    self.steps.full += 1;
                }
            }
            None => {
                physics.step();
                self.steps.full += 1;
            }
        }
    }

    /// The farthest any point of a robot geom can move from this state to an RK4 stage [m],
    /// base translation left out.
    fn reach(&mut self, physics: &Data) -> f64 {
        let half = 0.5 * self.timestep;
        for ((u, v), a) in self
            .speeds
            .iter_mut()
            .zip(physics.qvel())
            .zip(physics.qacc())
        {
            *u = v.abs() + half * (2.0 * a.abs() + ACCELERATION_FLOOR);
        }
        let speeds = &self.speeds;
        let fastest = self
            .levers
            .iter()
            .map(|dofs| dofs.iter().map(|&(i, l)| speeds[i] * l).sum::<f64>())
            .fold(0.0, f64::max);
        self.timestep * fastest
    }
}

/// Time, qpos and qvel of `physics` into `out`.
fn state_of(physics: &Data, out: &mut Vec<f64>) {
    out.clear();
    out.push(physics.time());
    out.extend_from_slice(physics.qpos());
    out.extend_from_slice(physics.qvel());
}

/// Whether two slices hold the same numbers bit for bit.
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// The dofs that move geom `g` and, for each, a bound on the distance from its axis to any
/// point of `g` in any posture [m] (1 for a slide); the free joint's translation is left out.
fn levers(model: &Model, g: GeomId) -> Vec<(usize, f64)> {
    let norm = |p: [f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let mut out = Vec::new();
    // From the body's origin to any point of the geom.
    let mut reach = norm(model.geom_pos(g)) + model.geom_rbound(g);
    let mut body = model.geom_body(g);
    while body.index() != 0 {
        let joints: Vec<JointId> = (0..model.njnt())
            .filter_map(|j| model.checked::<JointId>(j).ok())
            .filter(|&j| model.joint_body(j) == body)
            .collect();
        // A joint turns the body about its anchor: the origin stays within twice the
        // anchors' offsets of where the body's offset puts it.
        let anchors: f64 = joints.iter().map(|&j| 2.0 * norm(model.joint_pos(j))).sum();
        for &j in &joints {
            let dof = model.joint_dofadr(j);
            match model.joint_type(j) {
                Ok(JointType::Hinge) => out.push((dof, reach + anchors)),
                Ok(JointType::Slide) => out.push((dof, 1.0)),
                Ok(JointType::Ball) => out.extend((0..3).map(|k| (dof + k, reach + anchors))),
                Ok(JointType::Free) => out.extend((3..6).map(|k| (dof + k, reach + anchors))),
                // An unknown type: every dof at an unbounded lever, so nothing is skipped.
                Err(_) => out.push((dof, f64::INFINITY)),
            }
        }
        reach += anchors + norm(model.body_pos(body));
        body = model
            .checked::<BodyId>(model.body_parents()[body.index()] as usize)
            .expect("a parent is a body");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hinged arm 0.5 m long beside a fixed sphere, 20 mm apart at rest.
    const ARM: &str = r#"<mujoco>
      <option gravity="0 0 0" integrator="RK4" timestep="0.001"/>
      <worldbody>
        <body name="base"><freejoint/>
          <geom type="sphere" size="0.05" pos="0 0.2 0"/>
          <body name="arm"><joint name="h" type="hinge" axis="0 0 1"/>
            <geom type="capsule" fromto="0 0 0 0.5 0 0" size="0.02"/></body>
        </body>
      </worldbody>
    </mujoco>"#;

    #[test]
    fn levers_bound_the_distance_from_each_axis() {
        let model = Model::from_xml_string(ARM).expect("valid MJCF");
        let arm_geom = model.checked::<GeomId>(1).unwrap();
        let l = levers(&model, arm_geom);
        // The hinge, then the free joint's rotation; never its translation (dofs 0..3).
        assert!(l.iter().all(|&(dof, _)| dof >= 3));
        let hinge = l
            .iter()
            .find(|(dof, _)| *dof == 6)
            .expect("the hinge moves the arm")
            .1;
        assert!(
            hinge >= 0.52 - 1e-12,
            "{hinge}: the capsule's tip is 0.52 m away"
        );
    }

    #[test]
    fn a_fast_joint_or_a_near_pair_keeps_the_collision_pass() {
        let model = Arc::new(Model::from_xml_string(ARM).expect("valid MJCF"));
        let base = model.checked::<BodyId>(1).unwrap();
        let mut skip = CollisionSkip::new(&model, base);
        assert!(skip.can_skip());
        let mut physics = Data::new(model.clone());
        physics.forward();
        skip.step(&mut physics, Some(0.02));
        assert_eq!(skip.steps().skipped, 1, "at rest, 20 mm apart");
        skip.step(&mut physics, Some(0.0005));
        assert_eq!(skip.steps().full, 1, "0.5 mm apart is within the slack");
        // 40 rad/s at 0.52 m: 21 mm a step, more than half of 20 mm.
        physics.qvel_mut()[6] = 40.0;
        skip.step(&mut physics, Some(0.02));
        assert_eq!(skip.steps().full, 2);
        // Flying as a whole at 100 m/s changes no distance.
        physics.qvel_mut()[6] = 0.0;
        physics.qvel_mut()[0] = 100.0;
        skip.step(&mut physics, Some(0.02));
        assert_eq!(skip.steps().skipped, 2);
    }
}

//! Tests of the cascade: priorities, bounds and the momentum equality against closed forms.

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |_, _| rng.gen_range(-1.0..1.0))
}

fn random_vector(rng: &mut ChaCha8Rng, len: usize) -> DVector<f64> {
    DVector::from_fn(len, |_, _| rng.gen_range(-1.0..1.0))
}

fn pinv(m: &DMatrix<f64>) -> DMatrix<f64> {
    m.clone().pseudo_inverse(1e-10).expect("eps is positive")
}

fn assert_close(a: &DVector<f64>, b: &DVector<f64>, tolerance: f64) {
    let error = (a - b).amax();
    assert!(error <= tolerance, "‖a − b‖∞ = {error:e} > {tolerance:e}");
}

/// `x₁ = (√W₁J₁)⁺√W₁v₁`, then `x₂ = x₁ + (√W₂J₂N₁)⁺ √W₂(v₂ − J₂x₁)` with `N₁ = I − J₁⁺J₁`.
fn null_space_projection(t1: &TaskTerm, t2: &TaskTerm) -> DVector<f64> {
    let n = t1.jacobian.ncols();
    let sqrt_w = |t: &TaskTerm| DMatrix::from_diagonal(&t.weight.map(f64::sqrt));
    let (s1, s2) = (sqrt_w(t1), sqrt_w(t2));
    let x1 = pinv(&(&s1 * &t1.jacobian)) * (&s1 * &t1.reference);
    let n1 = DMatrix::identity(n, n) - pinv(&t1.jacobian) * &t1.jacobian;
    x1.clone() + pinv(&(&s2 * &t2.jacobian * &n1)) * (&s2 * (&t2.reference - &t2.jacobian * &x1))
}

#[test]
fn priorities_match_the_null_space_projection() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    // (3×10, 4×10): both levels exactly solvable; (3×10, 12×10): level 2 is a weighted least
    // squares in level 1's null space, so its weights matter.
    for (m2, weighted) in [(4, false), (12, true), (4, true)] {
        for _ in 0..10 {
            let n = 10;
            let weight = |rng: &mut ChaCha8Rng, m: usize| {
                if weighted {
                    DVector::from_fn(m, |_, _| rng.gen_range(0.1..2.0))
                } else {
                    DVector::from_element(m, 1.0)
                }
            };
            let t1 = TaskTerm {
                jacobian: random_matrix(&mut rng, 3, n),
                reference: random_vector(&mut rng, 3),
                weight: weight(&mut rng, 3),
            };
            let t2 = TaskTerm {
                jacobian: random_matrix(&mut rng, m2, n),
                reference: random_vector(&mut rng, m2),
                weight: weight(&mut rng, m2),
            };
            let expected = null_space_projection(&t1, &t2);
            // With ε = 0 the fast path returns the minimum-norm minimiser of each level, which is
            // what the pseudo-inverses compute.
            let solution = Ihqp::new(0.0)
                .solve(n, &[vec![t1.clone()], vec![t2.clone()]], &[])
                .unwrap();
            assert_close(&solution.qdot, &expected, 1e-9);
            assert_close(
                &(&t1.jacobian * &solution.qdot),
                &(&t1.jacobian * &expected),
                1e-9,
            );
            assert_close(
                &(&t2.jacobian * &solution.qdot),
                &(&t2.jacobian * &expected),
                1e-9,
            );
            // A tiny ε only moves the answer by O(ε).
            let solution = Ihqp::new(1e-12)
                .solve(n, &[vec![t1], vec![t2]], &[])
                .unwrap();
            assert_close(&solution.qdot, &expected, 1e-8);
        }
    }
}

#[test]
fn clarabel_cascade_matches_the_unique_closed_form() {
    // 3 + 4 rows on 7 variables: the hierarchy determines q̇ completely, so any exact solver must
    // land on the closed form, even with ε = 0 where level 1 alone has many minimisers.
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..10 {
        let t1 = TaskTerm::uniform(
            random_matrix(&mut rng, 3, 7),
            random_vector(&mut rng, 3),
            1.0,
        );
        let t2 = TaskTerm::uniform(
            random_matrix(&mut rng, 4, 7),
            random_vector(&mut rng, 4),
            1.0,
        );
        let expected = null_space_projection(&t1, &t2);
        let mut ihqp = Ihqp::new(0.0);
        ihqp.qp.fast_path = false;
        let solution = ihqp.solve(7, &[vec![t1], vec![t2]], &[]).unwrap();
        assert!(solution
            .levels
            .iter()
            .all(|l| l.as_ref().unwrap().path == SolvePath::Clarabel));
        assert_close(&solution.qdot, &expected, 1e-6);
    }
}

/// Random 3-level problem on `n` variables with a 6-row momentum-like equality `A q̇ = 0` and box
/// bounds of half-width `bound` on the joints `q̇[6..]`.
fn random_cascade(
    rng: &mut ChaCha8Rng,
    n: usize,
    bound: f64,
) -> (Vec<Vec<TaskTerm>>, Vec<LinearConstraint>) {
    let levels = vec![
        vec![TaskTerm::uniform(
            random_matrix(rng, 4, n),
            random_vector(rng, 4),
            1.0,
        )],
        vec![
            TaskTerm::uniform(random_matrix(rng, 3, n), random_vector(rng, 3), 2.0),
            TaskTerm::uniform(random_matrix(rng, 2, n), random_vector(rng, 2), 0.5),
        ],
        vec![TaskTerm {
            jacobian: DMatrix::identity(n, n),
            reference: random_vector(rng, n),
            weight: DVector::from_fn(n, |i, _| if i < 6 { 0.0 } else { 1.0 }),
        }],
    ];
    let mut bounds = DMatrix::zeros(n - 6, n);
    for i in 0..n - 6 {
        bounds[(i, i + 6)] = 1.0;
    }
    let constraints = vec![
        LinearConstraint::equality(random_matrix(rng, 6, n), DVector::zeros(6)),
        LinearConstraint {
            matrix: bounds,
            lower: DVector::from_element(n - 6, -bound),
            upper: DVector::from_element(n - 6, bound),
        },
    ];
    (levels, constraints)
}

fn level_residual(terms: &[TaskTerm], qdot: &DVector<f64>) -> f64 {
    terms.iter().map(|t| t.cost(qdot)).sum()
}

#[test]
fn a_lower_level_never_worsens_a_higher_one() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let ihqp = Ihqp::new(1e-6);
    for _ in 0..20 {
        let (levels, constraints) = random_cascade(&mut rng, 20, 1e3);
        let full = ihqp.solve(20, &levels, &constraints).unwrap();
        for k in 0..levels.len() {
            let alone = ihqp.solve(20, &levels[..=k], &constraints).unwrap();
            let before = level_residual(&levels[k], &alone.qdot);
            let after = level_residual(&levels[k], &full.qdot);
            assert!(
                (after - before).abs() <= 1e-8 * (1.0 + before),
                "level {k}: {before} alone, {after} after the cascade"
            );
        }
    }
}

#[test]
fn active_bounds_hold_and_keep_higher_levels_optimal() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    let ihqp = Ihqp::new(1e-6);
    let mut clarabel_levels = 0;
    for _ in 0..20 {
        let (levels, constraints) = random_cascade(&mut rng, 20, 0.15);
        let full = ihqp.solve(20, &levels, &constraints).unwrap();
        clarabel_levels += full
            .levels
            .iter()
            .filter(|l| l.as_ref().unwrap().path == SolvePath::Clarabel)
            .count();
        let joints = full.qdot.rows(6, 14);
        assert!(
            joints.amax() <= 0.15 + 1e-7,
            "bound violated: {}",
            joints.amax()
        );
        for k in 0..levels.len() {
            let alone = ihqp.solve(20, &levels[..=k], &constraints).unwrap();
            let before = level_residual(&levels[k], &alone.qdot);
            let after = level_residual(&levels[k], &full.qdot);
            assert!(
                after <= before + 1e-6 * (1.0 + before),
                "level {k}: {before} alone, {after} after the cascade"
            );
        }
    }
    assert!(
        clarabel_levels >= 20,
        "bounds were rarely active ({clarabel_levels})"
    );
}

#[test]
fn momentum_equality_holds_at_every_level() {
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let ihqp = Ihqp::new(1e-6);
    for bound in [1e3, 0.15] {
        for _ in 0..10 {
            let (levels, constraints) = random_cascade(&mut rng, 20, bound);
            let a = &constraints[0].matrix;
            for k in 0..levels.len() {
                let solution = ihqp.solve(20, &levels[..=k], &constraints).unwrap();
                let momentum = (a * &solution.qdot).amax();
                assert!(momentum <= 1e-8, "level {k}: ‖A q̇‖∞ = {momentum:e}");
            }
        }
    }
}

#[test]
fn zero_weight_rows_are_left_to_lower_levels() {
    // Level 0 tracks q̇ = 1 on rows 0, 1 only; level 1 then sets rows 2, 3 freely.
    let posture = TaskTerm {
        jacobian: DMatrix::identity(4, 4),
        reference: DVector::from_element(4, 1.0),
        weight: DVector::from_vec(vec![1.0, 1.0, 0.0, 0.0]),
    };
    let lower = TaskTerm::uniform(
        DMatrix::identity(4, 4).rows(2, 2).into_owned(),
        DVector::from_element(2, 5.0),
        1.0,
    );
    let solution = Ihqp::new(0.0)
        .solve(4, &[vec![posture], vec![lower]], &[])
        .unwrap();
    assert_close(
        &solution.qdot,
        &DVector::from_vec(vec![1.0, 1.0, 5.0, 5.0]),
        1e-12,
    );
}

#[test]
fn repeated_tasks_do_not_overconstrain() {
    // The same task at two levels stacks identical rows; compression keeps the QP well posed.
    let mut rng = ChaCha8Rng::seed_from_u64(15);
    let task = TaskTerm::uniform(
        random_matrix(&mut rng, 3, 6),
        random_vector(&mut rng, 3),
        1.0,
    );
    let last = TaskTerm::uniform(
        random_matrix(&mut rng, 2, 6),
        random_vector(&mut rng, 2),
        1.0,
    );
    let once = Ihqp::new(1e-6)
        .solve(6, &[vec![task.clone()], vec![last.clone()]], &[])
        .unwrap();
    let twice = Ihqp::new(1e-6)
        .solve(6, &[vec![task.clone()], vec![task], vec![last]], &[])
        .unwrap();
    assert_close(&once.qdot, &twice.qdot, 1e-9);
    assert!(twice
        .levels
        .iter()
        .all(|l| l.as_ref().unwrap().path == SolvePath::FastPath));
}

#[test]
fn infeasible_constraints_name_the_first_level() {
    let task = TaskTerm::uniform(DMatrix::identity(2, 2), DVector::zeros(2), 1.0);
    let constraints = vec![LinearConstraint {
        matrix: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
        lower: DVector::from_vec(vec![1.0, 1.0, f64::NEG_INFINITY]),
        upper: DVector::from_vec(vec![f64::INFINITY, f64::INFINITY, 1.0]),
    }];
    let error = Ihqp::new(1e-6)
        .solve(2, &[vec![task.clone()], vec![task]], &constraints)
        .unwrap_err();
    assert!(
        matches!(
            &error,
            IhqpError::Level {
                level: 0,
                source: QpError::Failed { .. }
            }
        ),
        "{error:?}"
    );
    assert_eq!(error.to_string(), "QP of level 0 failed");
}

#[test]
fn a_failing_lower_level_is_named() {
    // Level 0 (q̇₀ = 0) is solved by the fast path; level 1 (q̇₁ = 5) pushes q̇₁ against its bound,
    // needs Clarabel, and one iteration is not enough.
    let level0 = TaskTerm::uniform(
        DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
        DVector::zeros(1),
        1.0,
    );
    let level1 = TaskTerm::uniform(
        DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
        DVector::from_element(1, 5.0),
        1.0,
    );
    let bound = LinearConstraint {
        matrix: DMatrix::from_row_slice(1, 2, &[0.0, 1.0]),
        lower: DVector::from_element(1, -1.0),
        upper: DVector::from_element(1, 1.0),
    };
    let mut ihqp = Ihqp::new(1e-6);
    ihqp.qp.max_iterations = 1;
    // Without the active-set step, level 1 (the only level with an active bound) needs Clarabel.
    ihqp.qp.active_set = false;
    let error = ihqp
        .solve(2, &[vec![level0], vec![level1]], &[bound])
        .unwrap_err();
    match error {
        IhqpError::Level {
            level: 1,
            source: QpError::Failed { status, .. },
        } => assert_eq!(status, "MaxIterations"),
        other => panic!("expected level 1 to fail, got {other:?}"),
    }
}

#[test]
fn rejects_bad_tasks_constraints_and_eps() {
    let task = TaskTerm::uniform(DMatrix::identity(2, 3), DVector::zeros(2), 1.0);
    let ihqp = Ihqp::new(1e-6);
    assert_eq!(
        ihqp.solve(4, &[vec![task.clone()]], &[])
            .unwrap_err()
            .to_string(),
        "level 0, task 0: jacobian is 2×3, expected 2×4"
    );
    let mut negative = task.clone();
    negative.weight[1] = -1.0;
    assert_eq!(
        ihqp.solve(3, &[vec![task.clone()], vec![task.clone(), negative]], &[])
            .unwrap_err()
            .to_string(),
        "level 1, task 1: weight[1] = -1 must be finite and >= 0"
    );
    let constraint = LinearConstraint::equality(DMatrix::identity(1, 3), DVector::zeros(2));
    assert_eq!(
        ihqp.solve(3, &[vec![task.clone()]], &[constraint])
            .unwrap_err()
            .to_string(),
        "constraint 0: lower has length 2, expected 1 (matrix rows)"
    );
    assert_eq!(
        Ihqp::new(-1.0).solve(3, &[vec![task]], &[]).unwrap_err(),
        IhqpError::InvalidRegularization { value: -1.0 }
    );
    assert_eq!(ihqp.solve(3, &[], &[]).unwrap_err(), IhqpError::NoLevels);
}

#[test]
fn the_identity_check_is_nalgebras_with_no_absolute_tolerance() {
    let n = 5;
    let mut cases = vec![DMatrix::<f64>::identity(n, n), DMatrix::zeros(n, n)];
    for (i, j, v) in [
        (0, 0, 1.0 + f64::EPSILON),
        (2, 2, 1.0 + 4.0 * f64::EPSILON),
        (1, 1, 1.0 - f64::EPSILON / 2.0),
        (3, 1, 1e-300),
        (1, 3, -0.0),
        (4, 4, f64::NAN),
        (0, 4, f64::INFINITY),
        (2, 2, f64::INFINITY),
    ] {
        let mut m = DMatrix::<f64>::identity(n, n);
        m[(i, j)] = v;
        cases.push(m);
    }
    let verdicts: Vec<bool> = cases.iter().map(is_identity).collect();
    let nalgebras: Vec<bool> = cases.iter().map(|m| m.is_identity(0.0)).collect();
    assert_eq!(verdicts, nalgebras);
    // Both kinds occur, so the comparison means something.
    assert!(
        verdicts.contains(&true) && verdicts.contains(&false),
        "{verdicts:?}"
    );
}

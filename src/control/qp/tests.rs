//! Tests of one QP level: closed forms, Clarabel as the reference, bounds, degenerate rows and warm starts.

mod unit {
    use super::super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn fast() -> QpOptions {
        QpOptions::default()
    }

    fn clarabel() -> QpOptions {
        QpOptions {
            fast_path: false,
            ..QpOptions::default()
        }
    }

    fn random_matrix(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |_, _| rng.gen_range(-1.0..1.0))
    }

    fn random_vector(rng: &mut ChaCha8Rng, len: usize) -> DVector<f64> {
        DVector::from_fn(len, |_, _| rng.gen_range(-1.0..1.0))
    }

    /// `H = MᵀM + 0.1 I`, well conditioned and positive definite.
    fn random_hessian(rng: &mut ChaCha8Rng, n: usize) -> DMatrix<f64> {
        let m = random_matrix(rng, n, n);
        m.tr_mul(&m) + DMatrix::identity(n, n) * 0.1
    }

    fn unconstrained(hessian: DMatrix<f64>, gradient: DVector<f64>) -> QpProblem {
        let n = gradient.len();
        QpProblem {
            hessian,
            gradient,
            constraints: DMatrix::zeros(0, n),
            lower: DVector::zeros(0),
            upper: DVector::zeros(0),
        }
    }

    /// The QP with equality rows `A x = b` appended.
    fn with_rows(
        mut problem: QpProblem,
        rows: &DMatrix<f64>,
        lower: &DVector<f64>,
        upper: &DVector<f64>,
    ) -> QpProblem {
        let m = problem.constraints.nrows();
        let k = rows.nrows();
        let n = problem.nv();
        let mut c = DMatrix::zeros(m + k, n);
        c.rows_mut(0, m).copy_from(&problem.constraints);
        c.rows_mut(m, k).copy_from(rows);
        problem.constraints = c;
        problem.lower =
            DVector::from_iterator(m + k, problem.lower.iter().chain(lower.iter()).copied());
        problem.upper =
            DVector::from_iterator(m + k, problem.upper.iter().chain(upper.iter()).copied());
        problem
    }

    fn assert_close(a: &DVector<f64>, b: &DVector<f64>, tolerance: f64) {
        let error = (a - b).amax();
        assert!(
            error <= tolerance,
            "‖a − b‖∞ = {error:e} > {tolerance:e}\na = {a}\nb = {b}"
        );
    }

    /// KKT system `[H Aᵀ; A 0] [x; λ] = [−g; b]`, solved by LU.
    fn kkt_by_hand(
        h: &DMatrix<f64>,
        g: &DVector<f64>,
        a: &DMatrix<f64>,
        b: &DVector<f64>,
    ) -> DVector<f64> {
        let (n, p) = (g.len(), b.len());
        let mut k = DMatrix::zeros(n + p, n + p);
        k.view_mut((0, 0), (n, n)).copy_from(h);
        k.view_mut((0, n), (n, p)).copy_from(&a.transpose());
        k.view_mut((n, 0), (p, n)).copy_from(a);
        let mut rhs = DVector::zeros(n + p);
        rhs.rows_mut(0, n).copy_from(&(-g));
        rhs.rows_mut(n, p).copy_from(b);
        let solution = k.lu().solve(&rhs).expect("KKT matrix is nonsingular");
        solution.rows(0, n).into_owned()
    }

    #[test]
    fn unconstrained_minimum_is_minus_h_inverse_g() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let h = random_hessian(&mut rng, 6);
        let g = random_vector(&mut rng, 6);
        let expected = -h.clone().cholesky().unwrap().solve(&g);
        let problem = unconstrained(h, g);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &expected, 1e-12);
        let solution = problem.solve(&clarabel()).unwrap();
        assert_eq!(solution.path, SolvePath::Clarabel);
        assert_close(&solution.x, &expected, 1e-7);
    }

    #[test]
    fn equality_constrained_minimum_matches_the_kkt_system() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let h = random_hessian(&mut rng, 7);
        let g = random_vector(&mut rng, 7);
        let a = random_matrix(&mut rng, 3, 7);
        let b = random_vector(&mut rng, 3);
        let expected = kkt_by_hand(&h, &g, &a, &b);
        let problem = with_rows(unconstrained(h, g), &a, &b, &b);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &expected, 1e-11);
        assert_close(&solution.x, &problem.solve(&clarabel()).unwrap().x, 1e-7);
    }

    #[test]
    fn box_constrained_2d_stops_at_the_active_bound() {
        // min (x₀ − 2)² + (x₁ − 0.5)² on the box [0, 1]²: the answer is (1, 0.5), x₀'s upper bound active.
        let problem = QpProblem {
            hessian: DMatrix::identity(2, 2) * 2.0,
            gradient: DVector::from_vec(vec![-4.0, -1.0]),
            constraints: DMatrix::identity(2, 2),
            lower: DVector::zeros(2),
            upper: DVector::from_element(2, 1.0),
        };
        let expected = DVector::from_vec(vec![1.0, 0.5]);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::ActiveSet);
        assert_eq!(solution.status, QpStatus::Solved);
        assert!(solution.iterations > 0);
        assert_close(&solution.x, &expected, 1e-12);
        let clarabel = problem
            .solve(&QpOptions {
                fast_path: false,
                ..fast()
            })
            .unwrap();
        assert_eq!(clarabel.path, SolvePath::Clarabel);
        assert_close(&clarabel.x, &expected, 1e-7);
        // Widening the box makes the bound inactive, and the fast path then finds (2, 0.5) exactly.
        let wide = QpProblem {
            upper: DVector::from_element(2, 3.0),
            ..problem
        };
        let solution = wide.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &DVector::from_vec(vec![2.0, 0.5]), 1e-14);
    }

    #[test]
    fn one_sided_and_free_rows_are_honoured() {
        // min ½‖x − (3, −3, 1)‖² with x₀ ≤ 1, x₁ ≥ −1 and a free row on x₂.
        let problem = QpProblem {
            hessian: DMatrix::identity(3, 3),
            gradient: DVector::from_vec(vec![-3.0, 3.0, -1.0]),
            constraints: DMatrix::identity(3, 3),
            lower: DVector::from_vec(vec![f64::NEG_INFINITY, -1.0, f64::NEG_INFINITY]),
            upper: DVector::from_vec(vec![1.0, f64::INFINITY, f64::INFINITY]),
        };
        let solution = problem.solve(&fast()).unwrap();
        assert_close(&solution.x, &DVector::from_vec(vec![1.0, -1.0, 1.0]), 1e-7);
    }

    /// Random problem with 2 equalities and box rows on every variable, of half-width `box_size`
    /// around the origin.
    fn random_problem(rng: &mut ChaCha8Rng, n: usize, box_size: f64) -> QpProblem {
        let h = random_hessian(rng, n);
        let g = random_vector(rng, n) * 3.0;
        let a = random_matrix(rng, 2, n);
        let b = random_vector(rng, 2) * 0.1;
        let problem = with_rows(unconstrained(h, g), &a, &b, &b);
        with_rows(
            problem,
            &DMatrix::identity(n, n),
            &DVector::from_element(n, -box_size),
            &DVector::from_element(n, box_size),
        )
    }

    #[test]
    fn fast_path_matches_clarabel_when_bounds_are_inactive() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..20 {
            let n = rng.gen_range(4..12);
            let problem = random_problem(&mut rng, n, 1e3);
            let fast_solution = problem.solve(&fast()).unwrap();
            assert_eq!(fast_solution.path, SolvePath::FastPath);
            let clarabel_solution = problem.solve(&clarabel()).unwrap();
            assert_close(&fast_solution.x, &clarabel_solution.x, 1e-7);
        }
    }

    #[test]
    fn clarabel_active_set_resolved_exactly_gives_the_same_point() {
        // With active bounds the fast path cannot answer, so check Clarabel independently: turning
        // its active rows into equalities, the exact equality-only solve must land on the same x.
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut tested = 0;
        for _ in 0..20 {
            let n = rng.gen_range(4..12);
            let problem = random_problem(&mut rng, n, 0.3);
            let solution = problem
                .solve(&QpOptions {
                    fast_path: false,
                    ..fast()
                })
                .unwrap();
            if problem.solve(&fast()).unwrap().path == SolvePath::FastPath {
                continue;
            }
            tested += 1;
            let cx = &problem.constraints * &solution.x;
            let mut pinned = problem.clone();
            for i in 2..problem.constraints.nrows() {
                if (cx[i] - problem.upper[i]).abs() < 1e-6 {
                    pinned.lower[i] = problem.upper[i];
                } else if (cx[i] - problem.lower[i]).abs() < 1e-6 {
                    pinned.upper[i] = problem.lower[i];
                }
            }
            let exact = pinned.solve(&fast()).unwrap();
            assert_ne!(exact.path, SolvePath::Clarabel);
            assert_close(&solution.x, &exact.x, 1e-7);
        }
        assert!(tested >= 10, "only {tested} problems had active bounds");
    }

    #[test]
    fn redundant_equality_rows_are_compressed_away() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = 8;
        let h = random_hessian(&mut rng, n);
        let g = random_vector(&mut rng, n);
        let a = random_matrix(&mut rng, 3, n);
        let b = random_vector(&mut rng, 3);
        let expected = kkt_by_hand(&h, &g, &a, &b);
        // Rows: a, 2a₀, a₀ + a₁ (consistent multiples and combinations), and a zero row with rhs 0.
        let mut rows = DMatrix::zeros(6, n);
        rows.rows_mut(0, 3).copy_from(&a);
        rows.row_mut(3).copy_from(&(a.row(0) * 2.0));
        rows.row_mut(4).copy_from(&(a.row(0) + a.row(1)));
        let rhs = DVector::from_vec(vec![b[0], b[1], b[2], 2.0 * b[0], b[0] + b[1], 0.0]);
        let problem = with_rows(unconstrained(h, g), &rows, &rhs, &rhs);
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &expected, 1e-11);
        assert_close(&problem.solve(&clarabel()).unwrap().x, &expected, 1e-7);
    }

    #[test]
    fn singular_hessian_gives_the_minimum_norm_minimiser() {
        // ½(x₀ + x₁ − 2)²: every point on x₀ + x₁ = 2 is optimal; the fast path picks (1, 1).
        let problem = unconstrained(
            DMatrix::from_element(2, 2, 1.0),
            DVector::from_vec(vec![-2.0, -2.0]),
        );
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::FastPath);
        assert_close(&solution.x, &DVector::from_vec(vec![1.0, 1.0]), 1e-12);
    }

    #[test]
    fn linear_cost_goes_to_clarabel_and_stops_at_the_box() {
        // H = 0: the equality-only problem is unbounded, so only the bounds make it solvable.
        let problem = QpProblem {
            hessian: DMatrix::zeros(2, 2),
            gradient: DVector::from_vec(vec![1.0, -1.0]),
            constraints: DMatrix::identity(2, 2),
            lower: DVector::from_element(2, -1.0),
            upper: DVector::from_element(2, 1.0),
        };
        let solution = problem.solve(&fast()).unwrap();
        assert_eq!(solution.path, SolvePath::Clarabel);
        assert_close(&solution.x, &DVector::from_vec(vec![-1.0, 1.0]), 1e-7);
    }

    #[test]
    fn infeasible_bounds_fail_with_a_status() {
        // x₀ ≥ 1, x₁ ≥ 1 and x₀ + x₁ ≤ 1 have no common point.
        let problem = QpProblem {
            hessian: DMatrix::identity(2, 2),
            gradient: DVector::zeros(2),
            constraints: DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
            lower: DVector::from_vec(vec![1.0, 1.0, f64::NEG_INFINITY]),
            upper: DVector::from_vec(vec![f64::INFINITY, f64::INFINITY, 1.0]),
        };
        match problem.solve(&fast()) {
            Err(QpError::Failed { status, .. }) => {
                assert!(status.contains("Infeasible"), "{status}")
            }
            other => panic!("expected Failed, got {other:?}"),
        }
    }

    #[test]
    fn inconsistent_equalities_fail_with_a_status() {
        // x₀ = 1 and x₀ = 2.
        let problem = QpProblem {
            hessian: DMatrix::identity(2, 2),
            gradient: DVector::zeros(2),
            constraints: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 1.0, 0.0]),
            lower: DVector::from_vec(vec![1.0, 2.0]),
            upper: DVector::from_vec(vec![1.0, 2.0]),
        };
        match problem.solve(&fast()) {
            Err(QpError::Failed { status, .. }) => {
                assert!(status.contains("Infeasible"), "{status}")
            }
            other => panic!("expected Failed, got {other:?}"),
        }
    }

    #[test]
    fn lower_above_upper_names_the_row() {
        let mut problem = with_rows(
            unconstrained(DMatrix::identity(2, 2), DVector::zeros(2)),
            &DMatrix::identity(2, 2),
            &DVector::from_vec(vec![0.0, 2.0]),
            &DVector::from_vec(vec![1.0, 1.0]),
        );
        let error = problem.solve(&fast()).unwrap_err();
        assert_eq!(
            error,
            QpError::InvalidBounds {
                row: 1,
                lower: 2.0,
                upper: 1.0
            }
        );
        assert_eq!(
            error.to_string(),
            "constraint row 1 has empty bounds [2, 1]"
        );
        problem.lower[1] = f64::INFINITY;
        problem.upper[1] = f64::INFINITY;
        assert!(matches!(
            problem.solve(&fast()),
            Err(QpError::InvalidBounds { row: 1, .. })
        ));
    }

    #[test]
    fn wrong_sizes_are_dimension_errors() {
        let good = with_rows(
            unconstrained(DMatrix::identity(3, 3), DVector::zeros(3)),
            &DMatrix::identity(3, 3),
            &DVector::zeros(3),
            &DVector::from_element(3, 1.0),
        );
        let mut bad = good.clone();
        bad.hessian = DMatrix::identity(3, 2);
        assert_eq!(
            bad.solve(&fast()).unwrap_err().to_string(),
            "hessian is 3×2, expected 3×3 (n = gradient length)"
        );
        let mut bad = good.clone();
        bad.constraints = DMatrix::zeros(3, 4);
        assert_eq!(
            bad.solve(&fast()).unwrap_err().to_string(),
            "constraints is 3×4, expected m×3 (n = gradient length)"
        );
        let mut bad = good.clone();
        bad.upper = DVector::zeros(2);
        assert_eq!(
            bad.solve(&fast()).unwrap_err().to_string(),
            "upper is length 2, expected length 3 (rows of constraints)"
        );
        let mut bad = good;
        bad.gradient = DVector::zeros(4);
        assert!(matches!(
            bad.solve(&fast()),
            Err(QpError::Dimension {
                what: "hessian",
                ..
            })
        ));
    }

    #[test]
    fn nan_is_not_finite() {
        let good = with_rows(
            unconstrained(DMatrix::identity(2, 2), DVector::zeros(2)),
            &DMatrix::identity(2, 2),
            &DVector::zeros(2),
            &DVector::from_element(2, 1.0),
        );
        let what = |problem: QpProblem| match problem.solve(&fast()) {
            Err(QpError::NotFinite { what }) => what,
            other => panic!("expected NotFinite, got {other:?}"),
        };
        let mut bad = good.clone();
        bad.hessian[(1, 0)] = f64::NAN;
        assert_eq!(what(bad), "hessian[(1, 0)]");
        let mut bad = good.clone();
        bad.gradient[1] = f64::INFINITY;
        assert_eq!(what(bad), "gradient[1]");
        let mut bad = good.clone();
        bad.constraints[(0, 1)] = f64::NAN;
        assert_eq!(what(bad), "constraints[(0, 1)]");
        let mut bad = good;
        bad.lower[0] = f64::NAN;
        assert_eq!(what(bad.clone()), "lower[0]");
        assert_eq!(
            QpError::NotFinite { what: what(bad) }.to_string(),
            "lower[0] is not finite"
        );
    }

    #[test]
    fn asymmetric_hessian_is_rejected() {
        let problem = unconstrained(
            DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]),
            DVector::zeros(2),
        );
        assert!(matches!(
            problem.solve(&fast()),
            Err(QpError::NotSymmetric { row: 0, col: 1, .. })
        ));
    }
}

mod warm_start {
    use super::super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng};

    /// Random convex QPs like one control level: 12 variables, 3 dense equalities, box bounds
    /// tight enough that several are active.
    fn random_problem(rng: &mut impl Rng) -> QpProblem {
        let n = 12;
        let j = DMatrix::from_fn(8, n, |_, _| rng.gen_range(-1.0..1.0));
        let hessian = j.transpose() * &j + DMatrix::identity(n, n) * 1e-3;
        let gradient = DVector::from_fn(n, |_, _| rng.gen_range(-3.0..3.0));
        let mut constraints = DMatrix::zeros(3 + n, n);
        let mut lower = DVector::zeros(3 + n);
        let mut upper = DVector::zeros(3 + n);
        for r in 0..3 {
            for c in 0..n {
                constraints[(r, c)] = rng.gen_range(-1.0..1.0);
            }
        }
        for i in 0..n {
            constraints[(3 + i, i)] = 1.0;
            lower[3 + i] = -rng.gen_range(0.05..0.5);
            upper[3 + i] = rng.gen_range(0.05..0.5);
        }
        QpProblem {
            hessian,
            gradient,
            constraints,
            lower,
            upper,
        }
    }

    #[test]
    fn warm_active_set_gives_clarabels_optimum_and_follows_a_drifting_problem() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let clarabel = QpOptions {
            fast_path: false,
            ..QpOptions::default()
        };
        let mut exact_paths = 0;
        for _ in 0..30 {
            let mut problem = random_problem(&mut rng);
            let mut warm = ActiveSet::default();
            for step in 0..5 {
                // Drift the problem a little, as between control ticks.
                problem.gradient += DVector::from_fn(12, |_, _| rng.gen_range(-0.05..0.05));
                let ours = problem
                    .solve_warm(&QpOptions::default(), &mut warm)
                    .unwrap();
                let reference = problem.solve(&clarabel).unwrap();
                let diff = (&ours.x - &reference.x).amax();
                assert!(
                    diff < 1e-5,
                    "step {step}: {:?} differs from Clarabel by {diff}",
                    ours.path
                );
                // Clarabel is accurate to its tolerance; the KKT point is at least as good.
                let cost = |x: &DVector<f64>| {
                    0.5 * x.dot(&(&problem.hessian * x)) + problem.gradient.dot(x)
                };
                assert!(
                    cost(&ours.x) <= cost(&reference.x) + 1e-10 * cost(&reference.x).abs().max(1.0),
                    "step {step}"
                );
                exact_paths += (ours.path != SolvePath::Clarabel) as usize;
                let cx = &problem.constraints * &ours.x;
                for i in 0..cx.len() {
                    assert!(cx[i] >= problem.lower[i] - 1e-9 && cx[i] <= problem.upper[i] + 1e-9);
                }
            }
        }
        assert!(
            exact_paths > 100,
            "the active-set step solves most drifting problems ({exact_paths}/150)"
        );
    }

    #[test]
    fn constrained_values_are_row_dot_bit_for_bit() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
        for (m, n) in [(1, 1), (7, 3), (40, 35), (93, 35)] {
            let mut problem = QpProblem::default();
            problem.constraints = DMatrix::from_fn(m, n, |_, _| {
                // Zeros, signed zeros and magnitudes far apart, where the order of adding shows.
                match rng.gen_range(0..6) {
                    0 => 0.0,
                    1 => -0.0,
                    2 => rng.gen_range(-1e12..1e12),
                    _ => rng.gen_range(-1.0..1.0),
                }
            });
            problem.lower =
                DVector::from_fn(m, |i, _| if i % 5 == 4 { f64::NEG_INFINITY } else { -1.0 });
            problem.upper =
                DVector::from_fn(m, |i, _| if i % 5 == 4 { f64::INFINITY } else { 1.0 });
            let mut rows = problem::Rows::default();
            rows.classify(&problem);
            for x in [
                DVector::from_fn(n, |_, _| rng.gen_range(-3.0..3.0)),
                DVector::from_element(n, -0.0),
            ] {
                let mut cx = DVector::zeros(0);
                problem.constrained_values(&rows, &x, &mut cx);
                for &i in &rows.constrained {
                    assert_eq!(
                        cx[i].to_bits(),
                        problem.row_dot(i, &x).to_bits(),
                        "{m}×{n}, row {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn is_diagonal_is_every_off_diagonal_entry_zero() {
        let plain = |h: &DMatrix<f64>| {
            (0..h.nrows()).all(|r| (0..h.ncols()).all(|c| r == c || h[(r, c)] == 0.0))
        };
        let mut cases = vec![DMatrix::zeros(0, 0), DMatrix::identity(35, 35) * 2.0];
        for (r, c, v) in [
            (0, 34, 1e-300),
            (34, 0, -0.0),
            (3, 4, f64::NAN),
            (5, 5, f64::NAN),
        ] {
            let mut h = DMatrix::identity(35, 35);
            h[(r, c)] = v;
            cases.push(h);
        }
        for h in &cases {
            assert_eq!(super::super::is_diagonal(h), plain(h), "{h}");
        }
    }
}

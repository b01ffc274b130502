//! The LMI modelling layer: vectorization conventions and small SDPs with known optima.

use approx::relative_eq;
use nalgebra::{dmatrix, DMatrix};
use proptest::prelude::*;
use qsr_sched::generators::{self, matrix, spd};
use qsr_sched::lmi::svec::{smat, svec, triangular_number};
use qsr_sched::lmi::{AffExpr, LmiError, LmiSettings, Problem, SolveStatus};

fn sym(m: DMatrix<f64>) -> DMatrix<f64> {
    (&m + m.transpose()) * 0.5
}

proptest! {
    #![proptest_config(generators::proptest_config(64, "proptest-regressions/lmi.txt"))]

    /// smat(svec(X)) = X for symmetric X.
    #[test]
    fn svec_round_trip(x in (1usize..=7).prop_flat_map(|n| matrix(n, n))) {
        let x = sym(x);
        let back = smat(&svec(&x)).unwrap();
        prop_assert!(relative_eq!(back, x, epsilon = 1e-14, max_relative = 1e-14));
        prop_assert_eq!(svec(&x).len(), triangular_number(x.nrows()));
    }

    /// ⟨svec X, svec Y⟩ = tr(XY).
    #[test]
    fn svec_preserves_the_trace_inner_product((x, y) in (1usize..=7).prop_flat_map(|n| (matrix(n, n), matrix(n, n)))) {
        let (x, y) = (sym(x), sym(y));
        let lhs: f64 = svec(&x).iter().zip(svec(&y)).map(|(a, b)| a * b).sum();
        let rhs = (&x * &y).trace();
        prop_assert!(relative_eq!(lhs, rhs, epsilon = 1e-12, max_relative = 1e-12));
    }

    /// min tr(CX) s.t. X ⪰ I has the optimum tr(C) at X = I for C ≻ 0: checks the sign and the
    /// √2 scaling of every off-diagonal entry in the compiled cone.
    #[test]
    fn psd_constraint_with_margin_has_the_known_optimum(c in (1usize..=5).prop_flat_map(spd)) {
        let n = c.nrows();
        let mut p = Problem::new();
        let x = p.symmetric(n);
        p.psd("X ⪰ I", x.expr(), 1.0).unwrap();
        p.minimize(&x.expr().inner(&c).unwrap()).unwrap();
        let sol = p.solve(&LmiSettings::default()).unwrap();
        prop_assert_eq!(sol.status, SolveStatus::Solved);
        prop_assert!(relative_eq!(sol.objective, c.trace(), epsilon = 1e-7, max_relative = 1e-7));
        prop_assert!(relative_eq!(sol.sym(&x), DMatrix::identity(n, n), epsilon = 1e-5, max_relative = 1e-5));
    }

    /// A sub-block of an affine expression is the same sub-block of its value at every point:
    /// $E_{[r_0 : r_0 + h,\; c_0 : c_0 + w]}(x) = E(x)_{[r_0 : r_0 + h,\; c_0 : c_0 + w]}$, for
    /// $E = L X R + C$ with $X$ a symmetric variable, every corner and shape.
    #[test]
    fn a_sub_block_evaluates_to_the_sub_block_of_the_value((l, r, c, x) in (1usize..=3, 1usize..=4, 1usize..=4).prop_flat_map(|(n, rows, cols)| (matrix(rows, n), matrix(n, cols), matrix(rows, cols), proptest::collection::vec(-2.0..2.0f64, triangular_number(n))))) {
        let mut p = Problem::new();
        let var = p.symmetric(l.ncols());
        let e = var.expr().lmul(&l).unwrap().rmul(&r).unwrap().add_constant(&c).unwrap();
        let full = e.eval(&x);
        let (rows, cols) = e.shape();
        for (r0, c0) in (0..rows).flat_map(|i| (0..cols).map(move |j| (i, j))) {
            for (h, w) in (1..=rows - r0).flat_map(|h| (1..=cols - c0).map(move |w| (h, w))) {
                let sub = e.sub_block(r0, c0, h, w).unwrap();
                prop_assert_eq!(sub.shape(), (h, w));
                let want = full.view((r0, c0), (h, w)).into_owned();
                prop_assert!(relative_eq!(sub.eval(&x), want, epsilon = 1e-14, max_relative = 1e-14));
            }
        }
        // Out of range: the error names the shape and the block's far corner.
        for ((r0, c0, h, w), corner) in [((rows - 1, 0, 2, 1), (rows + 1, 1)), ((0, cols, 1, 1), (1, cols + 1))] {
            match e.sub_block(r0, c0, h, w) {
                Err(LmiError::Dimension { op: "sub_block", left, right }) => {
                    prop_assert_eq!((left, right), ((rows, cols), corner));
                }
                other => prop_assert!(false, "{:?}", other.map(|x| x.shape())),
            }
        }
    }

    /// The products of an affine expression are the products of its value at every point:
    /// $(LXR + C)(x) = L\,X(x)\,R + C$, with $X(x)$ the variable's own value there
    /// (`lmul` and `rmul` against nalgebra's products).
    #[test]
    fn products_evaluate_to_the_products_of_the_value((l, r, c, x) in (1usize..=3, 1usize..=4, 1usize..=4).prop_flat_map(|(n, rows, cols)| (matrix(rows, n), matrix(n, cols), matrix(rows, cols), proptest::collection::vec(-2.0..2.0f64, triangular_number(n))))) {
        let mut p = Problem::new();
        let var = p.symmetric(l.ncols());
        let e = var.expr().lmul(&l).unwrap().rmul(&r).unwrap().add_constant(&c).unwrap();
        let want = &l * var.expr().eval(&x) * &r + &c;
        prop_assert!(relative_eq!(e.eval(&x), want, epsilon = 1e-13, max_relative = 1e-13));
    }

    /// Scaling an affine expression scales its value at every point: $(\alpha E)(x) = \alpha
    /// E(x)$, constant and variable terms alike, for $E = L X R + C$.
    #[test]
    fn a_scaled_expression_evaluates_to_the_scaled_value((l, r, c, x) in (1usize..=3, 1usize..=4, 1usize..=4).prop_flat_map(|(n, rows, cols)| (matrix(rows, n), matrix(n, cols), matrix(rows, cols), proptest::collection::vec(-2.0..2.0f64, triangular_number(n)))), alpha in -5.0..5.0f64) {
        let mut p = Problem::new();
        let var = p.symmetric(l.ncols());
        let e = var.expr().lmul(&l).unwrap().rmul(&r).unwrap().add_constant(&c).unwrap();
        prop_assert!(relative_eq!(e.scale(alpha).eval(&x), e.eval(&x) * alpha, epsilon = 1e-13, max_relative = 1e-13));
    }
}

#[test]
fn largest_eigenvalue_by_sdp() {
    // min t s.t. tI − A ⪰ 0 gives t = λ_max(A) = 3 for A = [[2, 1], [1, 2]].
    let a = dmatrix![2.0, 1.0; 1.0, 2.0];
    let mut p = Problem::new();
    let t = p.scalar();
    p.psd(
        "tI − A ⪰ 0",
        t.times(&DMatrix::identity(2, 2))
            .sub(&AffExpr::constant(a))
            .unwrap(),
        0.0,
    )
    .unwrap();
    p.minimize(&t.expr()).unwrap();
    let sol = p.solve(&LmiSettings::default()).unwrap();
    assert!(relative_eq!(
        sol.scalar(t),
        3.0,
        epsilon = 1e-8,
        max_relative = 1e-8
    ));
    // The iteration limit reaches the solver: one interior-point step cannot solve it.
    let one_step = LmiSettings {
        max_iter: 1,
        ..LmiSettings::default()
    };
    assert_eq!(
        p.solve(&one_step).unwrap().status,
        SolveStatus::MaxIterations
    );
    // The absolute gap tolerance reaches the solver too: with the relative one at 1e-14, a
    // loose absolute tolerance (0.1) stops in fewer iterations than the default 1e-9.
    let tight_rel = LmiSettings {
        tol_gap_rel: 1e-14,
        ..LmiSettings::default()
    };
    let loose_abs = LmiSettings {
        tol_gap_abs: 0.1,
        ..tight_rel.clone()
    };
    let (tight, loose) = (
        p.solve(&tight_rel).unwrap().iterations,
        p.solve(&loose_abs).unwrap().iterations,
    );
    assert!(loose < tight, "{loose} vs {tight} iterations");
}

#[test]
fn equality_and_block_expressions() {
    // X symmetric 2×2 with X₁₂ = 0.3 (via a block equality), X ⪰ 0, minimise X₁₁ + X₂₂:
    // the optimum is X = [[0.3, 0.3], [0.3, 0.3]] with value 0.6.
    let mut p = Problem::new();
    let x = p.symmetric(2);
    let x12 = x.expr().sub_block(0, 1, 1, 1).unwrap();
    p.equal("X12 = 0.3", x12.add_constant(&dmatrix![-0.3]).unwrap())
        .unwrap();
    p.psd("X ⪰ 0", x.expr(), 0.0).unwrap();
    p.minimize(&x.expr().trace().unwrap()).unwrap();
    let sol = p.solve(&LmiSettings::default()).unwrap();
    assert!(relative_eq!(
        sol.objective,
        0.6,
        epsilon = 1e-7,
        max_relative = 1e-7
    ));
    let blk = AffExpr::block(&[
        vec![x.expr(), AffExpr::zeros(2, 1)],
        vec![AffExpr::zeros(1, 2), AffExpr::constant(dmatrix![1.0])],
    ])
    .unwrap();
    assert_eq!(blk.shape(), (3, 3));
    assert!(relative_eq!(
        sol.value(&blk)[(2, 2)],
        1.0,
        epsilon = 1e-12,
        max_relative = 1e-12
    ));
}

/// A block matrix needs at least one block, the same number of blocks in every block row, one
/// height per block row and one width per block column; a symmetric variable of size $n$ is
/// $n\times n$.
#[test]
fn block_matrices_need_matching_blocks() {
    let mut p = Problem::new();
    let x = p.symmetric(3);
    assert_eq!((x.n(), x.expr().shape()), (3, (3, 3)));
    let dim = |r: Result<AffExpr, LmiError>| matches!(r, Err(LmiError::Dimension { .. }));
    assert!(dim(AffExpr::block(&[])));
    assert!(dim(AffExpr::block(&[vec![]])));
    let z = AffExpr::zeros;
    assert!(dim(AffExpr::block(&[
        vec![z(1, 1), z(1, 2)],
        vec![z(1, 1)]
    ])));
    assert!(dim(AffExpr::block(&[vec![z(1, 1), z(2, 2)]])));
    assert!(dim(AffExpr::block(&[vec![z(1, 1)], vec![z(1, 2)]])));
    let ok = AffExpr::block(&[
        vec![z(1, 1), z(1, 2)],
        vec![z(2, 1), x.expr().sub_block(0, 0, 2, 2).unwrap()],
    ]);
    assert_eq!(ok.unwrap().shape(), (3, 3));
}

/// `scalar_ge` on a matrix expression is entrywise: minimising $\langle W, X\rangle$ over a
/// $2\times 3$ matrix variable with $X_{ij} \ge$ 1 (the weights $W > 0$ all different) has the
/// optimum $X = \mathbf 1\mathbf 1^\top$ with value $\sum W_{ij}$; shifted by $X - B$ with a
/// constant $B$ it is $X = B + \mathbf 1\mathbf 1^\top$.
#[test]
fn a_matrix_lower_bound_holds_entrywise() {
    let w = dmatrix![1.0, 2.0, 3.0; 4.0, 5.0, 6.0];
    let b = dmatrix![0.5, -1.0, 2.0; 0.0, 3.0, -2.5];
    for shift in [DMatrix::zeros(2, 3), b.clone()] {
        let mut p = Problem::new();
        let x = p.matrix(2, 3);
        p.scalar_ge("X - B ≥ 1", x.expr().add_constant(&-&shift).unwrap(), 1.0)
            .unwrap();
        p.minimize(&x.expr().inner(&w).unwrap()).unwrap();
        let sol = p.solve(&LmiSettings::default()).unwrap();
        let want = shift.add_scalar(1.0);
        assert!(
            relative_eq!(sol.mat(&x), want, epsilon = 1e-6, max_relative = 1e-6),
            "{}",
            sol.mat(&x)
        );
        let value: f64 = w.component_mul(&want).sum();
        assert!(relative_eq!(sol.objective, value, max_relative = 1e-6));
    }
}

#[test]
fn infeasible_status_is_carried_through() {
    // X ⪰ I and X ⪯ 0 cannot both hold.
    let mut p = Problem::new();
    let x = p.symmetric(2);
    p.psd("X ⪰ I", x.expr(), 1.0).unwrap();
    p.nsd("X ⪯ 0", x.expr(), 0.0).unwrap();
    let sol = p.solve(&LmiSettings::default()).unwrap();
    assert!(sol.status.is_infeasible(), "{:?}", sol.status);
}

#[test]
fn bad_constraints_are_errors() {
    let mut p = Problem::new();
    let f = p.matrix(2, 3);
    assert!(matches!(
        p.psd("non-square", f.expr(), 0.0),
        Err(LmiError::NotSquare { .. })
    ));
    let g = p.matrix(2, 2);
    assert!(matches!(
        p.psd("asymmetric", g.expr(), 0.0),
        Err(LmiError::NotSymmetric { .. })
    ));
    let x = p.symmetric(2);
    assert!(matches!(
        p.psd("negative margin", x.expr(), -1.0),
        Err(LmiError::Margin { .. })
    ));
    assert!(matches!(
        p.psd("nan", AffExpr::constant(dmatrix![f64::NAN]), 0.0),
        Err(LmiError::NonFinite { .. })
    ));
    assert!(matches!(
        x.expr().add(&f.expr()),
        Err(LmiError::Dimension { .. })
    ));
    let mut other = Problem::new();
    assert!(matches!(
        other.psd("foreign", x.expr(), 0.0),
        Err(LmiError::UnknownVariable { .. })
    ));
    let bad = LmiSettings {
        tol_feas: -1.0,
        ..LmiSettings::default()
    };
    assert!(matches!(
        bad.validate(),
        Err(LmiError::Settings {
            field: "tol_feas",
            ..
        })
    ));
    // A tolerance must be positive: zero is refused too (the solver cannot reach it).
    let zero = LmiSettings {
        tol_gap_abs: 0.0,
        ..LmiSettings::default()
    };
    assert!(matches!(
        zero.validate(),
        Err(LmiError::Settings {
            field: "tol_gap_abs",
            ..
        })
    ));
    assert_eq!(p.constraint_names(), Vec::<&str>::new());
}

/// The KKT solver is `"qdldl"` or, in a build with the crate feature `faer`, `"faer"`; anything
/// else (or `"faer"` without the feature, saying so) is refused naming `direct_solve_method`.
#[test]
fn the_kkt_solver_is_one_the_build_has() {
    let with = |m: &'static str| LmiSettings {
        direct_solve_method: m,
        ..LmiSettings::default()
    };
    let refused = |m| {
        matches!(
            with(m).validate(),
            Err(LmiError::Settings {
                field: "direct_solve_method",
                ..
            })
        )
    };
    assert!(with("qdldl").validate().is_ok());
    assert!(refused("ldl") && refused(""));
    assert_eq!(refused("faer"), !cfg!(feature = "faer"));
    // Without the feature the reason says what is missing, not that the name is unknown.
    if !cfg!(feature = "faer") {
        let reason = match with("faer").validate() {
            Err(LmiError::Settings { reason, .. }) => reason,
            other => panic!("{other:?}"),
        };
        assert!(reason.contains("feature"), "{reason}");
    }
}

/// `constraint_names` lists every accepted constraint's name in the order added, whatever its
/// kind (PSD, equality, scalar inequality), and none of the refused ones.
#[test]
fn constraint_names_are_the_accepted_ones_in_order() {
    let mut p = Problem::new();
    let x = p.symmetric(2);
    let t = p.scalar();
    p.psd("X ⪰ 0", x.expr(), 0.0).unwrap();
    assert!(p.psd("refused", x.expr(), -1.0).is_err());
    p.equal(
        "X = I",
        x.expr()
            .sub(&AffExpr::constant(DMatrix::identity(2, 2)))
            .unwrap(),
    )
    .unwrap();
    p.scalar_ge("t ≥ 1", t.expr(), 1.0).unwrap();
    assert_eq!(p.constraint_names(), vec!["X ⪰ 0", "X = I", "t ≥ 1"]);
}

/// A block outside the expression is refused with both extents: the expression's shape and
/// the block's far corner $(r_0 + \text{rows}, c_0 + \text{cols})$.
#[test]
fn an_out_of_range_sub_block_names_its_extent() {
    let mut p = Problem::new();
    let x = p.symmetric(3);
    match x.expr().sub_block(1, 2, 3, 2) {
        Err(LmiError::Dimension { op, left, right }) => {
            assert_eq!((op, left, right), ("sub_block", (3, 3), (4, 4)));
        }
        other => panic!("{other:?}"),
    }
}

/// The decision variables are counted as declared: a scalar (1), a symmetric 3 × 3
/// ($3 \cdot 4/2 = 6$) and a general 2 × 3 (6).
#[test]
fn the_variables_are_counted_as_declared() {
    let mut p = Problem::new();
    assert_eq!(p.n_vars(), 0);
    let _ = p.scalar();
    assert_eq!(p.n_vars(), 1);
    let _ = p.symmetric(3);
    assert_eq!(p.n_vars(), 7);
    let _ = p.matrix(2, 3);
    assert_eq!(p.n_vars(), 13);
}

//! The physically consistent fit: least squares over the full parameter vector subject to
//! every body's 4x4 pseudo-inertia being positive semidefinite (a mass distribution exists)
//! and to bounds (friction and motor inertia non-negative by default), solved with Clarabel,
//! and its independent verification.
//!
//! # Method
//!
//! With `J_b(pi)` the pseudo-inertia of body `b` (linear in `pi`, see [`pseudo_inertia`]), the
//! problem is `min || D (W pi - tau) ||` s.t. `J_b(pi) >= 0` (PSD) for every body and
//! `lower <= pi_k <= upper` for every [`Bound`]. The objective is the epigraph of a
//! second-order cone on `R pi - Q^T D tau` (`R` of the QR of the column-equilibrated weighted
//! regressor, so the solver never sees the squared condition number of the normal equations).
//!
//! Clarabel's PSD cone needs its `sdp` feature, which links a system BLAS/LAPACK; so the LMIs
//! are imposed by cutting planes on its second-order and linear cones instead: every 2x2
//! principal minor of each `J_b` as a rotated second-order cone from the start (exact
//! necessary conditions), then, round after round, for each body whose current `J_b` has an
//! eigenvalue below `-tolerance * trace(J_b)`, three cuts: the 2x2 block of `J_b` on `(v, w)`,
//! `v` the eigenvector of the smallest eigenvalue and `w` each other eigenvector, must be
//! PSD with the margin [`CUT_MARGIN`]` * trace(J_b)` on its diagonal (again a rotated
//! second-order cone). The loop stops when no body needs a cut (`converged`), or at the round
//! limit. Each round is a convex conic problem whose feasible set contains the PSD one up to
//! the margin, so the rounds' optimal values rise to the LMI-constrained optimum (the margin
//! moves it by about its size, far below any parameter's uncertainty). [`verify`] then checks
//! the result independently of the solver.
//!
//! Why cones and a margin: plane cuts `v^T J_b v >= 0` converge linearly (the next round's
//! smallest eigenvector tilts off the plane; on the strong-noise test of
//! `tests/suite/identify.rs` the violation fell by about 0.6 a round and 100 rounds were not
//! enough), and a cut with no margin is met by the interior-point solver only to its own
//! tolerance, so the direction it cuts is violated again by ~1e-9 of the trace the next round.
//! The cones follow the curvature of the PSD boundary in three planes through `v`, and the
//! margin, well above the solver's tolerance, leaves the round's solution strictly inside its
//! cuts.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};
use nalgebra::{DVector, Matrix3, Matrix4, SymmetricEigen, Vector4};
use serde::Serialize;

use super::{IdentifyError, Stacked};
use crate::dynamics::DynamicModel;

/// A bound on one full parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Bound {
    /// Index into the full parameter vector.
    pub index: usize,
    /// Its name ([`DynamicModel::parameter_names`]).
    pub name: String,
    /// Lower bound (the parameter's unit), if any.
    pub lower: Option<f64>,
    /// Upper bound, if any.
    pub upper: Option<f64>,
}

/// The default bounds: Coulomb and viscous friction (`.fc`, `.fv`) and motor inertias (`.ia`)
/// non-negative. Masses need none: a PSD pseudo-inertia has `m >= 0`.
pub fn default_bounds(model: &DynamicModel) -> Vec<Bound> {
    model
        .parameter_names()
        .iter()
        .enumerate()
        .filter(|(_, n)| n.ends_with(".fc") || n.ends_with(".fv") || n.ends_with(".ia"))
        .map(|(index, name)| Bound {
            index,
            name: name.clone(),
            lower: Some(0.0),
            upper: None,
        })
        .collect()
}

/// Options of [`consistent_fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConsistentOptions {
    /// Bounds on parameters (e.g. [`default_bounds`] and mass limits).
    pub bounds: Vec<Bound>,
    /// Per-joint weights of the residual (all 1, or [`super::wls_weights`]).
    pub weights: Vec<f64>,
    /// Eigenvalues of each pseudo-inertia must be at least `-tolerance * trace` (dimensionless).
    pub tolerance: f64,
    /// Most cutting-plane rounds.
    pub max_rounds: usize,
    /// A prior (full parameters, e.g. the spec's) and its weight `lambda` (dimensionless, on
    /// the column-equilibrated parameters): the objective gains `lambda || z - z_prior ||^2 / || z_prior ||^2`.
    /// The regressor leaves the non-base directions free and the feasible set is unbounded
    /// along some of them; a small `lambda` (1e-6) makes the optimum unique and bounded for the
    /// interior-point solver while moving the base parameters by about `lambda`. `None`: none.
    pub prior: Option<(DVector<f64>, f64)>,
}

/// The result of [`consistent_fit`].
#[derive(Debug, Clone)]
pub struct ConsistentFit {
    /// Full parameters (layout of [`DynamicModel::parameter_names`]).
    pub params: DVector<f64>,
    /// Cutting-plane rounds solved (1: the 2x2 minors sufficed).
    pub rounds: usize,
    /// Whether the last round needed no cut: every pseudo-inertia's smallest eigenvalue at
    /// least `-tolerance * trace`. `false`: the round limit stopped the loop while some body
    /// was further outside; the result is then projected onto the feasible set, by
    /// [`clipped`](Self::clipped), so it is feasible and that close to the optimum.
    pub converged: bool,
    /// Eigenvector cuts added (2x2 cones, three per body and round that needed them).
    pub cuts: usize,
    /// Interior-point iterations over all rounds.
    pub iterations: u32,
    /// Largest negative eigenvalue raised to zero by the final clip, relative to its body's
    /// trace: at most `tolerance` when [`converged`](Self::converged), since eigenvalues in
    /// `[-tolerance * trace, 0)` are accepted and then clipped.
    pub clipped: f64,
    /// The independent check of the result.
    pub verification: Verification,
}

/// Pseudo-inertia `J = [[S, h], [h^T, m]]` of one body's standard parameters
/// `[m, mx, my, mz, Ixx, Ixy, Iyy, Ixz, Iyz, Izz]` (frame origin, frame axes): `h = m c`,
/// `S = integral of r r^T dm = tr(I)/2 1 - I`. A mass distribution with these parameters exists
/// iff `J` is positive semidefinite (Wensing, Kim, Slotine 2017).
pub fn pseudo_inertia(p: &[f64]) -> Matrix4<f64> {
    let i = Matrix3::new(p[4], p[5], p[7], p[5], p[6], p[8], p[7], p[8], p[9]);
    let s = Matrix3::identity() * (0.5 * i.trace()) - i;
    let mut j = Matrix4::zeros();
    j.fixed_view_mut::<3, 3>(0, 0).copy_from(&s);
    for k in 0..3 {
        j[(k, 3)] = p[1 + k];
        j[(3, k)] = p[1 + k];
    }
    j[(3, 3)] = p[0];
    j
}

/// The check of one body's pseudo-inertia.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PseudoInertiaCheck {
    /// Body frame.
    pub body: String,
    /// Smallest eigenvalue (kg m^2, mixed with kg: the entries' units).
    pub min_eigenvalue: f64,
    /// Trace (the scale of the tolerance).
    pub trace: f64,
    /// `min_eigenvalue >= -tolerance * |trace|`.
    pub ok: bool,
}

/// The check of one bound.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BoundCheck {
    /// The bound.
    pub bound: Bound,
    /// The parameter's value.
    pub value: f64,
    /// Within the bound up to `tolerance * max(1, |bound|)`.
    pub ok: bool,
}

/// Feasibility of a full parameter vector, computed from the parameters alone (not from the
/// solver's slacks).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verification {
    /// Relative tolerance used.
    pub tolerance: f64,
    /// One entry per body.
    pub bodies: Vec<PseudoInertiaCheck>,
    /// One entry per bound.
    pub bounds: Vec<BoundCheck>,
    /// Every check passed.
    pub feasible: bool,
}

/// Checks every body's pseudo-inertia for positive semidefiniteness (eigenvalues by nalgebra's
/// symmetric eigensolver) and every bound, with relative `tolerance`.
pub fn verify(
    model: &DynamicModel,
    pi: &DVector<f64>,
    bounds: &[Bound],
    tolerance: f64,
) -> Verification {
    let names = model.parameter_names();
    let bodies: Vec<PseudoInertiaCheck> = (0..model.num_bodies())
        .map(|b| {
            let j = pseudo_inertia(&pi.as_slice()[10 * b..10 * b + 10]);
            let min = SymmetricEigen::new(j).eigenvalues.min();
            let trace = j.trace();
            PseudoInertiaCheck {
                body: names[10 * b].trim_end_matches(".m").to_string(),
                min_eigenvalue: min,
                trace,
                ok: min >= -tolerance * trace.abs(),
            }
        })
        .collect();
    let bounds: Vec<BoundCheck> = bounds
        .iter()
        .map(|b| {
            let v = pi[b.index];
            let slack = |x: f64| tolerance * x.abs().max(1.0);
            let ok = b.lower.is_none_or(|l| v >= l - slack(l))
                && b.upper.is_none_or(|u| v <= u + slack(u));
            BoundCheck {
                bound: b.clone(),
                value: v,
                ok,
            }
        })
        .collect();
    let feasible = bodies.iter().all(|b| b.ok) && bounds.iter().all(|b| b.ok);
    Verification {
        tolerance,
        bodies,
        bounds,
        feasible,
    }
}

/// Coefficients `d J[r][c] / d pi_k` of one body (10 entries, the body's parameter order).
fn coefficients(r: usize, c: usize) -> [f64; 10] {
    let mut out = [0.0; 10];
    for (k, o) in out.iter_mut().enumerate() {
        let mut unit = [0.0; 10];
        unit[k] = 1.0;
        *o = pseudo_inertia(&unit)[(r, c)];
    }
    out
}

/// Margin of the eigenvector cuts, relative to the body's pseudo-inertia trace: a cut asks
/// `v^T J v >= CUT_MARGIN * trace(J)` (and the same of the other diagonal of its 2x2 block).
/// Well above the interior-point solver's feasibility tolerance (~1e-8 on the scaled
/// problem), so that a round's solution is strictly inside its cuts (see the module
/// documentation); chosen on the strong-noise test (margin 1e-7: 51 rounds, 1e-6: 32,
/// 1e-5: 15), where it changed the residual by 3e-6 of itself.
pub const CUT_MARGIN: f64 = 1e-5;

/// One linear form of the scaled variables: `(variable, coefficient)` pairs.
type Row = Vec<(usize, f64)>;

/// The physically consistent least-squares fit of the full parameters (see the module
/// documentation for the method).
pub fn consistent_fit(
    model: &DynamicModel,
    data: &Stacked,
    options: &ConsistentOptions,
) -> Result<ConsistentFit, IdentifyError> {
    let p = model.parameters().len();
    let n = data.n;
    let rows = data.w.nrows();
    if rows < p {
        return Err(IdentifyError::Data {
            source_name: data.source.clone(),
            problem: format!("{rows} equations for {p} parameters"),
        });
    }
    if options.weights.len() != n {
        return Err(IdentifyError::Options(format!(
            "{} weights for {n} joints",
            options.weights.len()
        )));
    }
    for b in &options.bounds {
        if let (Some(l), Some(u)) = (b.lower, b.upper)
            && l > u
        {
            return Err(IdentifyError::Options(format!(
                "bound on {}: lower {l} above upper {u}",
                b.name
            )));
        }
    }
    // Weighted, column-equilibrated regressor (pi = D z) and its QR.
    let mut a = data.w.clone();
    let mut rhs = data.tau.clone();
    for r in 0..rows {
        let w = options.weights[r % n];
        a.row_mut(r).scale_mut(w);
        rhs[r] *= w;
    }
    let d: Vec<f64> = (0..p)
        .map(|c| {
            let s = a.column(c).norm();
            if s > 0.0 { 1.0 / s } else { 1.0 }
        })
        .collect();
    for (c, s) in d.iter().enumerate() {
        a.column_mut(c).scale_mut(*s);
    }
    let qr = a.qr();
    qr.q_tr_mul(&mut rhs);
    let r = qr.r();
    let c = rhs.rows(0, p).into_owned();
    // The objective scaled to order 1.
    let norm = c.norm().max(f64::MIN_POSITIVE);
    let r = r / norm;
    let c = c / norm;

    // Fixed cones: objective SOC, 2x2 minors per body, bounds.
    let t = p; // the epigraph variable
    let mut soc_rows: Vec<(Row, f64)> = vec![(vec![(t, 1.0)], 0.0)];
    for i in 0..p {
        let row: Row = (0..p)
            .filter(|&k| r[(i, k)] != 0.0)
            .map(|k| (k, r[(i, k)]))
            .collect();
        soc_rows.push((row, c[i]));
    }
    if let Some((prior, lambda)) = &options.prior {
        if prior.len() != p || lambda.is_nan() || *lambda < 0.0 {
            return Err(IdentifyError::Options(format!(
                "prior: {} entries (need {p}), weight {lambda} (need >= 0)",
                prior.len()
            )));
        }
        // Relative to the prior's size, so that `lambda` means the same for any data.
        let z0 = DVector::from_fn(p, |k, _| prior[k] / d[k]);
        let s = lambda.sqrt() / z0.norm().max(f64::MIN_POSITIVE);
        for k in 0..p {
            soc_rows.push((vec![(k, s)], s * prior[k] / d[k]));
        }
    }
    let entry = |b: usize, i: usize, j: usize, s: f64| -> Row {
        coefficients(i, j)
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(k, v)| (10 * b + k, s * v * d[10 * b + k]))
            .collect()
    };
    let mut minors: Vec<[(Row, f64); 3]> = Vec::new();
    for b in 0..model.num_bodies() {
        for i in 0..4 {
            for j in i + 1..4 {
                // [[a, x], [x, c]] >= 0  <=>  || (2x, a - c) || <= a + c.
                let (ea, ec, ex) = (
                    entry(b, i, i, 1.0),
                    entry(b, j, j, 1.0),
                    entry(b, i, j, 2.0),
                );
                let neg: Row = ec.iter().map(|&(k, v)| (k, -v)).collect();
                minors.push([
                    ([ea.clone(), ec.clone()].concat(), 0.0),
                    (ex, 0.0),
                    ([ea, neg].concat(), 0.0),
                ]);
            }
        }
    }
    let mut linear: Vec<(Row, f64)> = Vec::new(); // row . z >= rhs
    for bd in &options.bounds {
        if let Some(l) = bd.lower {
            linear.push((vec![(bd.index, d[bd.index])], l));
        }
        if let Some(u) = bd.upper {
            linear.push((vec![(bd.index, -d[bd.index])], -u));
        }
    }
    let settings = DefaultSettings {
        verbose: false,
        max_iter: 500,
        ..DefaultSettings::default()
    };
    // `s u^T J_b(pi) w` as a row of the scaled variables.
    let units: Vec<Matrix4<f64>> = (0..10)
        .map(|k| {
            let mut unit = [0.0; 10];
            unit[k] = 1.0;
            pseudo_inertia(&unit)
        })
        .collect();
    let form = |b: usize, u: &Vector4<f64>, w: &Vector4<f64>, s: f64| -> Row {
        (0..10)
            .map(|k| (10 * b + k, s * u.dot(&(units[k] * w)) * d[10 * b + k]))
            .filter(|&(_, x)| x != 0.0)
            .collect()
    };
    let mut rounds = 0;
    let mut cuts = 0;
    let mut iterations = 0;
    let mut largest_clip = 0.0;
    loop {
        rounds += 1;
        let z = solve(p + 1, &soc_rows, &minors, &linear, settings.clone())
            .map_err(IdentifyError::Solver)?;
        iterations += z.1;
        let pi = DVector::from_fn(p, |k, _| d[k] * z.0[k]);
        let mut added = 0;
        for b in 0..model.num_bodies() {
            let j = pseudo_inertia(&pi.as_slice()[10 * b..10 * b + 10]);
            let eig = SymmetricEigen::new(j);
            let scale = j.trace().abs();
            let (low, &lambda) = eig
                .eigenvalues
                .iter()
                .enumerate()
                .min_by(|x, y| x.1.total_cmp(y.1))
                .expect("4 eigenvalues");
            if lambda >= -options.tolerance * scale {
                continue;
            }
            let mu = CUT_MARGIN * scale;
            let v = eig.eigenvectors.column(low).into_owned();
            // The 2x2 block of J on (v, w), v the eigenvector of the smallest eigenvalue and
            // w each other one, PSD with the margin: [[a - mu, x], [x, c - mu]] >= 0 <=>
            // || (2x, a - c) || <= a + c - 2 mu. Unlike a plane v^T J v >= mu, the cone
            // follows the curvature of the PSD boundary around v, so the next round's
            // smallest eigenvector cannot simply tilt off the cut. Together the three blocks
            // contain v^T J v >= mu for every negative eigenvalue's direction.
            for e in (0..4).filter(|&e| e != low) {
                let w = eig.eigenvectors.column(e).into_owned();
                let (ra, rc, rx) = (
                    form(b, &v, &v, 1.0),
                    form(b, &w, &w, 1.0),
                    form(b, &v, &w, 2.0),
                );
                let neg: Row = rc.iter().map(|&(k, x)| (k, -x)).collect();
                minors.push([
                    ([ra.clone(), rc].concat(), 2.0 * mu),
                    (rx, 0.0),
                    ([ra, neg].concat(), 0.0),
                ]);
                added += 1;
            }
        }
        cuts += added;
        if added == 0 || rounds >= options.max_rounds {
            let pi = clip(model, pi, &mut largest_clip);
            let verification = verify(model, &pi, &options.bounds, options.tolerance);
            return Ok(ConsistentFit {
                params: pi,
                rounds,
                converged: added == 0,
                cuts,
                iterations,
                clipped: largest_clip,
                verification,
            });
        }
    }
}

/// Each body's pseudo-inertia with its negative eigenvalues set to zero (the parameters read
/// back from the clipped matrix: `m = J_33`, `h = J_{0..3, 3}`, `I = tr(S) 1 - S`); records the
/// largest clip relative to the trace.
fn clip(model: &DynamicModel, mut pi: DVector<f64>, largest: &mut f64) -> DVector<f64> {
    for b in 0..model.num_bodies() {
        let j = pseudo_inertia(&pi.as_slice()[10 * b..10 * b + 10]);
        let eig = SymmetricEigen::new(j);
        let min = eig.eigenvalues.min();
        if min >= 0.0 {
            continue;
        }
        *largest = f64::max(*largest, -min / j.trace().abs().max(f64::MIN_POSITIVE));
        let lam = eig.eigenvalues.map(|x| x.max(0.0));
        let jc = eig.eigenvectors * Matrix4::from_diagonal(&lam) * eig.eigenvectors.transpose();
        let sm = jc.fixed_view::<3, 3>(0, 0).into_owned();
        let i = Matrix3::identity() * sm.trace() - sm;
        let p = &mut pi.as_mut_slice()[10 * b..10 * b + 10];
        p[0] = jc[(3, 3)];
        p[1] = jc[(0, 3)];
        p[2] = jc[(1, 3)];
        p[3] = jc[(2, 3)];
        p[4] = i[(0, 0)];
        p[5] = i[(0, 1)];
        p[6] = i[(1, 1)];
        p[7] = i[(0, 2)];
        p[8] = i[(1, 2)];
        p[9] = i[(2, 2)];
    }
    pi
}

/// One Clarabel solve: minimise the last variable `t` subject to the objective cone
/// `(t, R z - c)`, the minors' cones and the linear rows (`row . z >= rhs`).
fn solve(
    vars: usize,
    soc_rows: &[(Row, f64)],
    minors: &[[(Row, f64); 3]],
    linear: &[(Row, f64)],
    settings: DefaultSettings<f64>,
) -> Result<(Vec<f64>, u32), String> {
    // Clarabel form: A x + s = b, s in K; a cone row "s = row . x - rhs" is A = -row, b = -rhs.
    let (mut ii, mut jj, mut vv) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut push = |row: &Row, rhs: f64, b: &mut Vec<f64>| {
        let m = b.len();
        for &(k, v) in row {
            ii.push(m);
            jj.push(k);
            vv.push(-v);
        }
        b.push(-rhs);
    };
    for (row, rhs) in soc_rows {
        push(row, *rhs, &mut b);
    }
    for m in minors {
        for (row, rhs) in m {
            push(row, *rhs, &mut b);
        }
    }
    for (row, rhs) in linear {
        push(row, *rhs, &mut b);
    }
    let mut cones = vec![SupportedConeT::SecondOrderConeT(soc_rows.len())];
    cones.extend(minors.iter().map(|_| SupportedConeT::SecondOrderConeT(3)));
    if !linear.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(linear.len()));
    }
    let a = CscMatrix::new_from_triplets(b.len(), vars, ii, jj, vv);
    let pm = CscMatrix::<f64>::zeros((vars, vars));
    let mut q = vec![0.0; vars];
    q[vars - 1] = 1.0;
    let mut solver = DefaultSolver::new(&pm, &q, &a, &b, &cones, settings)
        .map_err(|e| format!("problem setup refused: {e}"))?;
    solver.solve();
    match solver.solution.status {
        // A stalled solve still returns its best iterate; it is accepted only because
        // everything that matters about it (the LMIs, the bounds) is verified afterwards.
        SolverStatus::Solved
        | SolverStatus::AlmostSolved
        | SolverStatus::InsufficientProgress
        | SolverStatus::MaxIterations
        | SolverStatus::NumericalError
            if solver.solution.x.iter().all(|v| v.is_finite()) =>
        {
            Ok((solver.solution.x.clone(), solver.info.iterations))
        }
        s => Err(format!(
            "Clarabel stopped with status {s:?} (infeasible bounds or numerical trouble)"
        )),
    }
}

//! Calibration without a plan: static intervals in arbitrary orientations (the `free` plan).
//!
//! At rest the sensor senses 1 g along the unknown up direction, so each static interval `i` with mean
//! output `U_i` must satisfy `|a_i| = 1` with `a_i = K⁻¹(U_i − U0)` (g). The fit minimises
//! `Σ w_i (|a_i| − 1)²`, the multi-position method of Tedaldi, Pretto and Menegatti (ICRA 2014, the
//! imu_tk library), also known as the ellipsoid fit.
//!
//! # Gauge
//!
//! A rotation `R` of the input frame leaves every `|a_i|` unchanged (`K·Rᵀ` fits as well as `K`), so
//! only 9 of the 12 parameters are identifiable: the bias `U0` and the metric `K⁻ᵀK⁻¹`. The gauge is
//! fixed as imu_tk does: `K` (and `T = K⁻¹`) is upper triangular with a positive diagonal. The input
//! frame's x axis is then the sensor's x output axis, and its xy plane the sensor's xy output plane.
//! Compare results only through the bias and the metric ([`metric`]), which do not depend on this.
//!
//! # Fit and uncertainties
//!
//! A linear (algebraic) ellipsoid fit gives the start; Levenberg–Marquardt on `r_i = |a_i| − 1` with
//! `T` upper triangular finishes. Each interval's weight is `1/var(r_i)` with
//! `var(r_i) = g_iᵀ·diag(s²/n)·g_i`, `g_i = Tᵀa_i/|a_i|`, from the interval's own standard deviation
//! and count (effective variance). The covariance is `(JᵀWJ)⁻¹`; the χ² test at 99.9% and the Birge
//! scaling are those of the least-squares solver (the same helpers). Without variances
//! the weights are one and the covariance is scaled by the residual variance.
//!
//! # Identifiability
//!
//! At least 10 intervals are needed (9 parameters, and one spare so that the fit can be tested; 9 give
//! an exactly determined fit and are refused, whatever `allow_exact` says: nothing would check them).
//! Their gravity directions must spread over the sphere: [`coverage`] measures the largest empty cap
//! and the conditioning of the direction design. A gap wider than [`GAP_WARNING_DEG`], or directions
//! clustered in a few orientations (design ratio below [`CLUSTER_WARNING_RATIO`], e.g. a six-position
//! tumble with short pauses), get a warning that names the orientation to add. Fewer than 10 intervals
//! are refused with the same advice, and with a pointer to `tumble6` when they lie near the axes.
//!
//! # Robustness
//!
//! Saturated intervals and those excluded by hand are left out as by the other solvers. When the χ²
//! test fails and an interval's externally studentized residual exceeds
//! [`SolveOptions::outlier_threshold`] (it was not static, or the hand pushed), it is left out, at
//! most two, and only when the fit without them passes the test and keeps at least [`MIN_INTERVALS`],
//! as [`super::lsq`] does; the exclusions are recorded in the fit summary.

use crate::solve::support;
use crate::solve::{
    Calibration, ExclusionReason, FitSummary, Method, ModelChoice, ModelKind, PlateauResidual, Solution,
    SolveOptions, UncertaintyBasis,
};
use crate::{AXIS_NAMES, Error, Mat3, Plan, Plateau, Result, SensorModel, Vec3};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// How the calibration JSON states the gauge of a free fit.
pub const GAUGE: &str = "imu_tk (Tedaldi, Pretto and Menegatti, ICRA 2014): K upper triangular with a \
                         positive diagonal; the input x axis is the sensor's x output axis and the input xy \
                         plane its xy output plane. Only the bias and the metric K^-T K^-1 are free of this \
                         choice.";

/// Identifiable parameters: the bias (3) and the metric (6).
pub const PARAMETERS: usize = 9;
/// Fewest intervals accepted: one more than the parameters, so that the fit can be tested.
pub const MIN_INTERVALS: usize = PARAMETERS + 1;
/// A gap in the gravity directions wider than this (angular radius, degrees) gets a warning.
pub const GAP_WARNING_DEG: f64 = 75.0;
/// A direction design whose smallest singular value is below this fraction of its largest gets a
/// warning: the directions cluster in a few orientations (24 random directions give about 0.15 to 0.3,
/// the six axis directions 0).
pub const CLUSTER_WARNING_RATIO: f64 = 0.01;
/// Intervals this close (degrees) to the six axis directions look like a six-position tumble.
const AXIS_ALIGNED_DEG: f64 = 15.0;
/// Singular values of the scaled Jacobian below this fraction of the largest: undetermined.
const RANK_TOLERANCE: f64 = 1e-9;
const MAX_ITERATIONS: usize = 200;
/// At most this many intervals are left out as outliers (as lsq).
const MAX_OUTLIER_REMOVALS: usize = 2;
/// Candidate directions for the largest empty cap.
const GAP_CANDIDATES: usize = 2000;

/// Names of the nine fitted parameters (`T = K⁻¹`, upper triangular).
const FIT_NAMES: [&str; 9] = ["U0x", "U0y", "U0z", "T_xx", "T_xy", "T_xz", "T_yy", "T_yz", "T_zz"];
/// Row and column of `T` for fitted parameters 3..9.
const UPPER: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// How well the gravity directions of the intervals cover the sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct Coverage {
    /// Directions used (unit vectors, sensor frame).
    pub intervals: usize,
    /// Angular radius (degrees) of the largest cap that holds no direction.
    pub largest_gap_deg: f64,
    /// Centre of that cap (unit vector): the orientation to add is this direction up.
    pub gap_centre: Vec3,
    /// The signed axis nearest to the gap's centre, as "−Z".
    pub nearest_axis: String,
    /// The gap's centre in words: the nearest axis ("−Z") when within 25° of it, else the signs of its
    /// large components ("−X+Y−Z").
    pub gap_name: String,
    /// Smallest singular value of the unit-free direction design (rows `[n_x², n_y², n_z², 2n_xn_y,
    /// 2n_xn_z, 2n_yn_z, n_x, n_y, n_z]`), over its largest; 0 when fewer than 9 directions.
    pub design_ratio: f64,
}

impl Coverage {
    /// "add orientations with −Z up (the largest gap, 72° in radius, is around (0.05, −0.10, −0.99))".
    pub fn advice(&self) -> String {
        let c = self.gap_centre;
        format!(
            "add orientations with {} up (the largest gap among the gravity directions, {:.0}° in radius, \
             is around ({:.2}, {:.2}, {:.2}))",
            self.gap_name, self.largest_gap_deg, c[0], c[1], c[2]
        )
    }
}

fn norm(v: Vec3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

fn dot(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn unit(v: Vec3) -> Option<Vec3> {
    let n = norm(v);
    (n.is_finite() && n > 0.0).then(|| [v[0] / n, v[1] / n, v[2] / n])
}

/// Fibonacci points on the sphere: nearly uniform candidate directions.
fn fibonacci(count: usize, index: usize) -> Vec3 {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    let z = 1.0 - 2.0 * (index as f64 + 0.5) / count as f64;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let phi = golden * index as f64;
    [r * phi.cos(), r * phi.sin(), z]
}

/// "+X", "−Z": the signed axis nearest to `v`.
fn nearest_axis(v: Vec3) -> String {
    let mut best = 0;
    for axis in 1..3 {
        if v[axis].abs() > v[best].abs() {
            best = axis;
        }
    }
    format!("{}{}", if v[best] >= 0.0 { "+" } else { "−" }, AXIS_NAMES[best].to_ascii_uppercase())
}

/// A direction in words: the nearest signed axis when within 25°, else the signs of the components
/// above 0.35 ("−X+Y−Z").
fn direction_name(v: Vec3) -> String {
    if v.iter().any(|c| c.abs() >= 25f64.to_radians().cos()) {
        return nearest_axis(v);
    }
    (0..3)
        .filter(|&k| v[k].abs() >= 0.35)
        .map(|k| format!("{}{}", if v[k] >= 0.0 { "+" } else { "−" }, AXIS_NAMES[k].to_ascii_uppercase()))
        .collect()
}

/// The coverage of some gravity directions (any length; they are normalised, zero ones skipped).
pub fn coverage(directions: &[Vec3]) -> Coverage {
    let units: Vec<Vec3> = directions.iter().filter_map(|&d| unit(d)).collect();
    let mut best = (f64::NEG_INFINITY, [0.0, 0.0, -1.0]);
    let axes = (0..6).map(|k| {
        let mut v = [0.0; 3];
        v[k / 2] = if k % 2 == 0 { 1.0 } else { -1.0 };
        v
    });
    for candidate in axes.chain((0..GAP_CANDIDATES).map(|i| fibonacci(GAP_CANDIDATES, i))) {
        // Angle to the nearest direction; 180° when there is none.
        let nearest = units.iter().map(|&u| dot(u, candidate).clamp(-1.0, 1.0)).fold(-1.0, f64::max);
        let angle = nearest.acos().to_degrees();
        if angle > best.0 + 1e-9 {
            best = (angle, candidate);
        }
    }
    let design_ratio = if units.len() >= PARAMETERS {
        let design = quadric_design(&units, 1.0);
        let sigma = design.singular_values();
        let max = sigma.max();
        if max > 0.0 { sigma.min() / max } else { 0.0 }
    } else {
        0.0
    };
    Coverage {
        intervals: units.len(),
        largest_gap_deg: best.0.max(0.0),
        gap_centre: best.1,
        nearest_axis: nearest_axis(best.1),
        gap_name: direction_name(best.1),
        design_ratio,
    }
}

/// Gravity directions of the intervals under a model: `K⁻¹(U − U0)` normalised. Intervals that give
/// no direction (singular model) are skipped.
pub fn directions(model: &SensorModel, plateaus: &[Plateau]) -> Vec<Vec3> {
    let Ok(inverse) = model.inverse_matrix() else { return Vec::new() };
    plateaus
        .iter()
        .filter_map(|p| {
            let d = [0, 1, 2].map(|c| p.mean[c] - model.bias[c]);
            let a = [0, 1, 2].map(|r| dot(inverse[r], d));
            unit(a)
        })
        .collect()
}

/// The metric `K⁻ᵀK⁻¹` (1/output² per g², symmetric): what `|a|` depends on, free of the gauge.
pub fn metric(model: &SensorModel) -> Result<Mat3> {
    let p = Matrix3::from_row_slice(&model.inverse_matrix()?.concat());
    let m = p.transpose() * p;
    Ok(std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)])))
}

/// The metric and its standard uncertainties, propagated from a covariance in lsq's parameter order
/// (`U0x, k_xx, k_yx, k_zx, U0y, ...`), as every linear solver reports it.
pub fn metric_with_uncertainty(model: &SensorModel, covariance: &[Vec<f64>]) -> Result<(Mat3, Mat3)> {
    let value = metric(model)?;
    if covariance.len() != 12 || covariance.iter().any(|row| row.len() != 12) {
        return Err(Error::invalid("covariance", "expected the 12 × 12 covariance of a linear model"));
    }
    let p = Matrix3::from_row_slice(&model.inverse_matrix()?.concat());
    // ∂M/∂K_rc with P = K⁻¹: dP = −P·E_rc·P, dM = dPᵀP + PᵀdP.
    let mut jacobian = [[[0.0; 12]; 3]; 3];
    for r in 0..3 {
        for c in 0..3 {
            let mut e = Matrix3::zeros();
            e[(r, c)] = 1.0;
            let dp = -(p * e * p);
            let dm = dp.transpose() * p + p.transpose() * dp;
            for i in 0..3 {
                for j in 0..3 {
                    jacobian[i][j][4 * r + 1 + c] = dm[(i, j)];
                }
            }
        }
    }
    let mut std = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let g = &jacobian[i][j];
            let mut variance = 0.0;
            for (a, row) in covariance.iter().enumerate() {
                for (b, value) in row.iter().enumerate() {
                    variance += g[a] * value * g[b];
                }
            }
            std[i][j] = variance.max(0.0).sqrt();
        }
    }
    if !std.iter().flatten().chain(value.iter().flatten()).all(|v| v.is_finite()) {
        return Err(Error::data("the metric's uncertainty is not finite"));
    }
    Ok((value, std))
}

/// One interval as the fit sees it, in scaled output units.
struct Interval {
    index: usize,
    x: Vector3<f64>,
    /// Variance of the mean per channel (scaled units²), when known.
    variance: Option<Vector3<f64>>,
}

/// Fitted parameters in scaled units: centre and the upper triangle of `T`.
#[derive(Clone, Copy)]
struct Parameters {
    centre: Vector3<f64>,
    t: Matrix3<f64>,
}

impl Parameters {
    fn from_vector(v: &DVector<f64>) -> Parameters {
        let mut t = Matrix3::zeros();
        for (k, &(r, c)) in UPPER.iter().enumerate() {
            t[(r, c)] = v[3 + k];
        }
        Parameters { centre: Vector3::new(v[0], v[1], v[2]), t }
    }

    fn to_vector(self) -> DVector<f64> {
        let mut v = DVector::zeros(PARAMETERS);
        for k in 0..3 {
            v[k] = self.centre[k];
        }
        for (k, &(r, c)) in UPPER.iter().enumerate() {
            v[3 + k] = self.t[(r, c)];
        }
        v
    }
}

/// Residuals, weights and the Jacobian (unweighted) at `p`.
struct Linearised {
    residuals: DVector<f64>,
    weights: DVector<f64>,
    jacobian: DMatrix<f64>,
}

fn linearise(p: &Parameters, intervals: &[Interval]) -> Option<Linearised> {
    let n = intervals.len();
    let mut residuals = DVector::zeros(n);
    let mut weights = DVector::from_element(n, 1.0);
    let mut jacobian = DMatrix::zeros(n, PARAMETERS);
    for (row, interval) in intervals.iter().enumerate() {
        let d = interval.x - p.centre;
        let a = p.t * d;
        let length = a.norm();
        if !(length.is_finite() && length > 0.0) {
            return None;
        }
        let direction = a / length;
        residuals[row] = length - 1.0;
        // ∂r/∂x = Tᵀ·â, so ∂r/∂centre = −Tᵀ·â.
        let gradient = p.t.transpose() * direction;
        for k in 0..3 {
            jacobian[(row, k)] = -gradient[k];
        }
        for (k, &(r, c)) in UPPER.iter().enumerate() {
            jacobian[(row, 3 + k)] = direction[r] * d[c];
        }
        if let Some(variance) = interval.variance {
            let v: f64 = (0..3).map(|k| gradient[k] * gradient[k] * variance[k]).sum();
            if !(v.is_finite() && v > 0.0) {
                return None;
            }
            weights[row] = 1.0 / v;
        }
    }
    Some(Linearised { residuals, weights, jacobian })
}

fn cost(l: &Linearised) -> f64 {
    l.residuals.iter().zip(l.weights.iter()).map(|(r, w)| w * r * r).sum()
}

/// One row per point of a quadric's design: the six terms of the symmetric `A` (cross terms doubled),
/// then the three linear terms times `linear`.
fn quadric_design<P: std::ops::Index<usize, Output = f64>>(points: &[P], linear: f64) -> DMatrix<f64> {
    let mut design = DMatrix::<f64>::zeros(points.len(), PARAMETERS);
    for (row, x) in points.iter().enumerate() {
        let values = [
            x[0] * x[0],
            x[1] * x[1],
            x[2] * x[2],
            2.0 * x[0] * x[1],
            2.0 * x[0] * x[2],
            2.0 * x[1] * x[2],
            linear * x[0],
            linear * x[1],
            linear * x[2],
        ];
        for (column, value) in values.iter().enumerate() {
            design[(row, column)] = *value;
        }
    }
    design
}

/// The algebraic ellipsoid fit: `xᵀAx + 2bᵀx = 1` by linear least squares, then centre and `T`.
fn algebraic_start(intervals: &[Interval]) -> Option<Parameters> {
    let n = intervals.len();
    if n < PARAMETERS {
        return None;
    }
    let points: Vec<Vector3<f64>> = intervals.iter().map(|interval| interval.x).collect();
    let design = quadric_design(&points, 2.0);
    let ones = DVector::from_element(n, 1.0);
    let solution = design.svd(true, true).solve(&ones, 1e-12).ok()?;
    let s = &solution;
    let a = Matrix3::new(s[0], s[3], s[4], s[3], s[1], s[5], s[4], s[5], s[2]);
    let b = Vector3::new(s[6], s[7], s[8]);
    let centre = -(a.try_inverse()? * b);
    let scale = 1.0 + centre.dot(&(a * centre));
    if !(scale.is_finite() && scale > 0.0) {
        return None;
    }
    let metric = a / scale;
    let cholesky = metric.cholesky()?;
    let t = cholesky.l().transpose();
    t.iter().chain(centre.iter()).all(|v| v.is_finite()).then_some(Parameters { centre, t })
}

/// The algebraic ellipsoid fit of some mean outputs as a model (`K` upper triangular), without weights
/// or uncertainties: a first look at a log. `None` with fewer than 9 outputs or when they lie on no
/// ellipsoid.
pub fn rough_model(means: &[Vec3]) -> Option<SensorModel> {
    let n = means.len() as f64;
    let mean: Vec3 = [0, 1, 2].map(|c| means.iter().map(|m| m[c]).sum::<f64>() / n);
    let spread =
        (means.iter().map(|m| (0..3).map(|c| (m[c] - mean[c]).powi(2)).sum::<f64>()).sum::<f64>() / n).sqrt();
    if !(spread.is_finite() && spread > 0.0) {
        return None;
    }
    let intervals: Vec<Interval> = means
        .iter()
        .enumerate()
        .map(|(index, m)| Interval {
            index,
            x: Vector3::from_fn(|c, _| (m[c] - mean[c]) / spread),
            variance: None,
        })
        .collect();
    let p = algebraic_start(&intervals)?;
    let k = p.t.try_inverse()? * spread;
    let model = SensorModel::linear(
        [0, 1, 2].map(|c| mean[c] + spread * p.centre[c]),
        std::array::from_fn(|i| std::array::from_fn(|j| k[(i, j)])),
    );
    model.bias.iter().chain(model.matrix.iter().flatten()).all(|v| v.is_finite()).then_some(model)
}

/// Levenberg–Marquardt from `start`; the weights follow the parameters (effective variance).
fn refine(start: Parameters, intervals: &[Interval]) -> Option<Parameters> {
    let mut p = start;
    let mut current = linearise(&p, intervals)?;
    let mut lambda = 1e-3;
    for _ in 0..MAX_ITERATIONS {
        let root = current.weights.map(f64::sqrt);
        let mut weighted = current.jacobian.clone();
        for (row, w) in root.iter().enumerate() {
            weighted.row_mut(row).scale_mut(*w);
        }
        let target = -current.residuals.component_mul(&root);
        let normal = weighted.transpose() * &weighted;
        let gradient = weighted.transpose() * &target;
        let before = cost(&current);
        let mut improved = false;
        for _ in 0..30 {
            let mut damped = normal.clone();
            for k in 0..PARAMETERS {
                damped[(k, k)] += lambda * normal[(k, k)].max(1e-300);
            }
            let Some(step) = damped.clone().cholesky().map(|c| c.solve(&gradient)) else {
                lambda *= 10.0;
                continue;
            };
            let trial = Parameters::from_vector(&(p.to_vector() + &step));
            match linearise(&trial, intervals) {
                Some(next) if cost(&next) <= before => {
                    let small = step.norm() <= 1e-13 * (1.0 + p.to_vector().norm());
                    let flat = before - cost(&next) <= 1e-14 * before.max(1e-300);
                    p = trial;
                    current = next;
                    lambda = (lambda / 10.0).max(1e-12);
                    improved = true;
                    if small || flat {
                        return Some(p);
                    }
                    break;
                }
                _ => lambda *= 10.0,
            }
        }
        if !improved {
            // No step lowers the cost: at the minimum to rounding.
            return Some(p);
        }
    }
    Some(p)
}

/// Makes `T`'s diagonal positive by flipping rows (a flip changes no `|a|`).
fn positive_diagonal(mut p: Parameters) -> Parameters {
    for r in 0..3 {
        if p.t[(r, r)] < 0.0 {
            for c in 0..3 {
                p.t[(r, c)] = -p.t[(r, c)];
            }
        }
    }
    p
}

/// "interval 3 (samples 100..900)": how messages name an interval (1-based).
fn describe(index: usize, plateau: &Plateau) -> String {
    match plateau.span {
        Some(span) => format!("interval {} (samples {}..{})", index + 1, span.start, span.end),
        None => format!("interval {}", index + 1),
    }
}

fn validate(plateaus: &[Plateau]) -> Result<()> {
    if plateaus.is_empty() {
        return Err(Error::data("no static intervals: the free calibration needs at least 10"));
    }
    // Positions are ignored: each row is checked as a free plan's.
    let free = crate::plan::free();
    for (index, plateau) in plateaus.iter().enumerate() {
        let name = describe(index, plateau);
        if plateau.set_g != 0.0 {
            return Err(Error::invalid(
                name,
                format!("has a set point of {} g; a free plan has static intervals only", plateau.set_g),
            ));
        }
        plateau.check(&free, &name)?;
    }
    Ok(())
}

/// Rough gravity directions before any fit: each channel centred on its mid-range and scaled by its
/// half range. Good enough to say which orientations are missing.
fn rough_directions(plateaus: &[Plateau]) -> Vec<Vec3> {
    let mut low = [f64::INFINITY; 3];
    let mut high = [f64::NEG_INFINITY; 3];
    for p in plateaus {
        for c in 0..3 {
            low[c] = low[c].min(p.mean[c]);
            high[c] = high[c].max(p.mean[c]);
        }
    }
    let half: Vec3 = [0, 1, 2].map(|c| ((high[c] - low[c]) / 2.0).max(f64::MIN_POSITIVE));
    plateaus
        .iter()
        .filter_map(|p| unit([0, 1, 2].map(|c| (p.mean[c] - (high[c] + low[c]) / 2.0) / half[c])))
        .collect()
}

/// Whether the directions all lie close to the six axis directions (a tumble).
fn axis_aligned(directions: &[Vec3]) -> bool {
    let limit = AXIS_ALIGNED_DEG.to_radians().cos();
    !directions.is_empty() && directions.iter().all(|d| d.iter().any(|v| v.abs() >= limit))
}

fn too_few(count: usize, directions: &[Vec3]) -> Error {
    let cover = coverage(directions);
    let tumble = if axis_aligned(directions) {
        format!(
            "; the {count} intervals lie within {AXIS_ALIGNED_DEG:.0}° of the axis directions: a six-position \
             tumble is calibrated with --plan tumble6"
        )
    } else {
        String::new()
    };
    Error::Undetermined {
        parameters: FIT_NAMES.iter().map(|s| s.to_string()).collect(),
        reason: format!(
            "a free calibration needs at least {MIN_INTERVALS} static intervals in different orientations \
             ({PARAMETERS} parameters, and one more to test the fit), and the data have {count}; {}{tumble}",
            cover.advice()
        ),
    }
}

/// The free (ellipsoid) calibration of the static intervals in `plateaus` (positions are ignored).
pub fn solve(plan: &Plan, plateaus: &[Plateau], options: &SolveOptions) -> Result<Solution> {
    plan.validate()?;
    if !matches!(plan.rig, crate::plan::Rig::GravityField { .. }) {
        return Err(Error::invalid(
            "method",
            format!(
                "the ellipsoid fit needs static intervals in the gravity field; plan {} is a centrifuge",
                plan.name
            ),
        ));
    }
    if options.model == ModelChoice::Fixed(ModelKind::Quadratic) {
        return Err(Error::invalid("model", "the free (ellipsoid) calibration is linear only"));
    }
    validate(plateaus)?;
    let screened = support::screen(plan, plateaus, options)?;
    let saturated = screened.saturated();
    let used = screened.used;
    let mut excluded = screened.excluded;
    let mut warnings = screened.warnings;
    let mut current = fit(plan, plateaus, &used, options)?;
    // As lsq: when the χ² test fails and one or two intervals stand out, leave them out only when
    // that makes the test pass (an interval that was not static), never below the minimum.
    if current.passes == Some(false)
        && let Some(threshold) = options.outlier_threshold.filter(|t| t.is_finite() && *t > 0.0)
    {
        let mut trial = used.clone();
        let mut removed: Vec<(usize, f64)> = Vec::new();
        let mut worst = current.worst;
        while removed.len() < MAX_OUTLIER_REMOVALS && trial.len() > MIN_INTERVALS {
            let Some((index, value)) = worst.filter(|&(_, t)| t > threshold) else { break };
            trial.retain(|&i| i != index);
            removed.push((index, value));
            let Ok(next) = fit(plan, plateaus, &trial, options) else { break };
            if next.passes == Some(true) {
                for &(index, studentized) in &removed {
                    warnings.push(format!(
                        "{} left out as an outlier (it may not have been static): studentized residual \
                         {studentized:.1} > {threshold}, and without it the model passes its χ² test",
                        describe(index, &plateaus[index])
                    ));
                    excluded.push(support::exclusion(
                        plateaus,
                        index,
                        ExclusionReason::Outlier { studentized },
                    ));
                }
                current = next;
                break;
            }
            worst = next.worst;
        }
    }
    let mut solution = current.solution;
    solution.saturated = saturated;
    excluded.sort_by_key(|e| e.plateau);
    solution.calibration.fit.excluded = excluded;
    warnings.append(&mut solution.warnings);
    solution.set_warnings(warnings);
    Ok(solution)
}

/// One fit, before the outlier handling.
struct FreeFit {
    solution: Solution,
    /// The worst externally studentized residual (interval, value) when it can be judged.
    worst: Option<(usize, f64)>,
    /// Whether the χ² test passes, when the fit is weighted.
    passes: Option<bool>,
}

/// One fit of the intervals `used`.
fn fit(plan: &Plan, plateaus: &[Plateau], used: &[usize], options: &SolveOptions) -> Result<FreeFit> {
    let mut warnings = Vec::new();
    let chosen: Vec<Plateau> = used.iter().map(|&i| plateaus[i].clone()).collect();
    if used.len() < MIN_INTERVALS {
        return Err(too_few(used.len(), &rough_directions(&chosen)));
    }

    // Scaled units: centred on the mean output and divided by the RMS distance from it.
    let n = used.len() as f64;
    let mean: Vec3 = [0, 1, 2].map(|c| chosen.iter().map(|p| p.mean[c]).sum::<f64>() / n);
    let spread =
        (chosen.iter().map(|p| (0..3).map(|c| (p.mean[c] - mean[c]).powi(2)).sum::<f64>()).sum::<f64>() / n)
            .sqrt();
    if !(spread.is_finite() && spread > 0.0) {
        return Err(Error::data(format!(
            "the {} static intervals all read the same output: one orientation cannot calibrate",
            used.len()
        )));
    }
    let usable = |p: &Plateau| {
        p.variance_of_mean().filter(|v| v.iter().all(|x| x.is_normal() && (x / spread / spread).is_normal()))
    };
    let weighted = chosen.iter().all(|p| usable(p).is_some());
    if !weighted && chosen.iter().any(|p| usable(p).is_some()) {
        warnings.push(
            "some intervals lack a standard deviation or count: all are weighted equally and the \
             uncertainties come from the scatter of the residuals"
                .to_string(),
        );
    }
    let intervals: Vec<Interval> = used
        .iter()
        .zip(&chosen)
        .map(|(&index, p)| Interval {
            index,
            x: Vector3::from_fn(|c, _| (p.mean[c] - mean[c]) / spread),
            variance: if weighted {
                usable(p).map(|v| Vector3::from_fn(|c, _| v[c] / (spread * spread)))
            } else {
                None
            },
        })
        .collect();

    let start = algebraic_start(&intervals)
        .unwrap_or(Parameters { centre: Vector3::zeros(), t: Matrix3::identity() });
    let fitted = refine(start, &intervals).ok_or_else(|| {
        Error::data("the free (ellipsoid) fit did not converge: the intervals reach no 1 g sphere")
    })?;
    let p = positive_diagonal(fitted);
    let l = linearise(&p, &intervals)
        .ok_or_else(|| Error::data("the free (ellipsoid) fit ended on a degenerate model"))?;

    // Covariance of the nine parameters from the weighted Jacobian, columns scaled to unit length.
    let mut weighted_jacobian = l.jacobian.clone();
    for (row, w) in l.weights.iter().enumerate() {
        weighted_jacobian.row_mut(row).scale_mut(w.sqrt());
    }
    let mut scale = [1.0; PARAMETERS];
    for (column, s) in scale.iter_mut().enumerate() {
        let norm = weighted_jacobian.column(column).norm();
        if norm > 0.0 && norm.is_finite() {
            *s = norm;
            weighted_jacobian.column_mut(column).scale_mut(1.0 / norm);
        }
    }
    let svd = weighted_jacobian
        .try_svd(true, true, f64::EPSILON, 10_000)
        .ok_or_else(|| Error::data("the free (ellipsoid) fit's Jacobian has no SVD"))?;
    let (Some(u_svd), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
        return Err(Error::data("the free (ellipsoid) fit's SVD did not converge"));
    };
    let sigma = &svd.singular_values;
    let sigma_max = sigma.max();
    let directions_now: Vec<Vec3> = intervals
        .iter()
        .filter_map(|i| {
            let a = p.t * (i.x - p.centre);
            unit([a[0], a[1], a[2]])
        })
        .collect();
    let cover = coverage(&directions_now);
    let mut null = Vec::new();
    for k in 0..sigma.len() {
        if sigma[k].is_nan() || sigma[k] <= RANK_TOLERANCE * sigma_max {
            for column in 0..PARAMETERS {
                if v_t[(k, column)].abs() > 1e-3 && !null.contains(&FIT_NAMES[column].to_string()) {
                    null.push(FIT_NAMES[column].to_string());
                }
            }
        }
    }
    if sigma_max.is_nan() || sigma_max <= 0.0 || !null.is_empty() {
        return Err(Error::Undetermined {
            parameters: if null.is_empty() {
                FIT_NAMES.iter().map(|s| s.to_string()).collect()
            } else {
                null
            },
            reason: format!(
                "the gravity directions of the {} intervals do not spread enough (T = K⁻¹); {}",
                intervals.len(),
                cover.advice()
            ),
        });
    }
    let mut covariance = DMatrix::<f64>::zeros(PARAMETERS, PARAMETERS);
    for k in 0..sigma.len() {
        let inverse = 1.0 / (sigma[k] * sigma[k]);
        for r in 0..PARAMETERS {
            for c in 0..PARAMETERS {
                covariance[(r, c)] += v_t[(k, r)] * v_t[(k, c)] * inverse / (scale[r] * scale[c]);
            }
        }
    }
    let chi2 = cost(&l);
    let dof = intervals.len() - PARAMETERS;
    let passes = weighted.then(|| chi2 <= support::chi2_quantile_999(dof));
    if !weighted {
        covariance.scale_mut(chi2 / dof as f64);
    } else if let Some(ratio) = support::birge_ratio(chi2, dof) {
        covariance.scale_mut(ratio * ratio);
        warnings.push(format!(
            "the model does not fit the data: χ²/dof = {:.4} over {dof} degrees of freedom (99.9% limit \
             {:.3}), uncertainties ×{ratio:.4} (Birge ratio); look for intervals that were not static, or \
             standard deviations that understate the noise of the means",
            chi2 / dof as f64,
            support::chi2_quantile_999(dof) / dof as f64
        ));
    }

    // Back to output units: U0 = mean + spread·centre, K = spread·T⁻¹; covariance in lsq's order.
    let k_scaled = p.t.try_inverse().ok_or_else(|| Error::data("the fitted T is singular"))?;
    let mut k = k_scaled * spread;
    // The gauge's zeros are exact (and not −0).
    for (r, c) in [(1, 0), (2, 0), (2, 1)] {
        k[(r, c)] = 0.0;
    }
    let bias: Vec3 = [0, 1, 2].map(|c| mean[c] + spread * p.centre[c]);
    let mut to_lsq = DMatrix::<f64>::zeros(12, PARAMETERS);
    for c in 0..3 {
        to_lsq[(4 * c, c)] = spread;
    }
    for (column, &(r, c)) in UPPER.iter().enumerate() {
        let mut e = Matrix3::zeros();
        e[(r, c)] = 1.0;
        let dk = -(k_scaled * e * k_scaled) * spread;
        for i in 0..3 {
            for j in 0..3 {
                to_lsq[(4 * i + 1 + j, 3 + column)] = dk[(i, j)];
            }
        }
    }
    let full = &to_lsq * covariance * to_lsq.transpose();
    let covariance_rows: Vec<Vec<f64>> = (0..12).map(|r| (0..12).map(|c| full[(r, c)]).collect()).collect();
    let model = SensorModel::linear(bias, std::array::from_fn(|i| std::array::from_fn(|j| k[(i, j)])));
    if !model
        .bias
        .iter()
        .chain(model.matrix.iter().flatten())
        .chain(covariance_rows.iter().flatten())
        .all(|v| v.is_finite())
    {
        return Err(Error::data("the free (ellipsoid) solution is not finite"));
    }
    let uncertainty = support::uncertainty_from_covariance(&covariance_rows);

    // Residuals per channel: the output minus its nearest point on the fitted 1 g ellipsoid.
    let mut residuals = Vec::with_capacity(intervals.len());
    let mut worst: Option<(usize, f64)> = None;
    for (row, interval) in intervals.iter().enumerate() {
        let plateau = &plateaus[interval.index];
        let a = p.t * (interval.x - p.centre);
        let length = a.norm();
        let on_sphere = a / length;
        let predicted = k * on_sphere;
        let residual: Vec3 = [0, 1, 2].map(|c| plateau.mean[c] - bias[c] - predicted[c]);
        let normalized = plateau
            .variance_of_mean()
            .map(|v| [0, 1, 2].map(|c| residual[c] / v[c].sqrt()))
            .filter(|v| v.iter().all(|x| x.is_finite()));
        residuals.push(PlateauResidual { plateau: interval.index, residual, normalized });
        // Externally studentized, as lsq: e/(s·√(1−h)), s from the other rows (at least 1 when
        // weighted). Residuals at rounding level (noise-free data) say nothing.
        let e = l.residuals[row] * l.weights[row].sqrt();
        let leverage = u_svd.row(row).norm_squared();
        let free = 1.0 - leverage;
        if dof >= 2 && free > 1e-9 && chi2 > 1e-20 * intervals.len() as f64 {
            let mut s2 = (chi2 - e * e / free) / (dof - 1) as f64;
            if weighted {
                s2 = s2.max(1.0);
            }
            let t = (e / (s2 * free).sqrt()).abs();
            if s2 > 0.0 && t.is_finite() && worst.is_none_or(|(_, w)| t > w) {
                worst = Some((interval.index, t));
            }
        }
    }
    if cover.design_ratio < CLUSTER_WARNING_RATIO {
        warnings.push(format!(
            "the gravity directions of the {} intervals cluster in a few orientations (direction design \
             ratio {:.1e} < {CLUSTER_WARNING_RATIO}): the bias is determined but the metric's cross terms \
             poorly, see their uncertainties; {}",
            intervals.len(),
            cover.design_ratio,
            cover.advice()
        ));
    } else if cover.largest_gap_deg > GAP_WARNING_DEG {
        warnings.push(format!(
            "the gravity directions of the {} intervals leave a gap: {}",
            intervals.len(),
            cover.advice()
        ));
    }
    let condition = sigma_max / sigma.min();
    let fit = FitSummary {
        residual_rms: support::residual_rms(&residuals)?,
        chi2_dof: weighted.then(|| chi2 / dof as f64),
        condition: if condition.is_finite() { condition } else { f64::MAX },
        plateaus: intervals.len(),
        adequate: passes,
        uncertainty_basis: match passes {
            None => UncertaintyBasis::ResidualScatter,
            Some(true) => UncertaintyBasis::PlateauVariances,
            Some(false) => UncertaintyBasis::ScaledForMisfit,
        },
        ..FitSummary::default()
    };
    let calibration = Calibration {
        uncertainty,
        fit,
        ..Calibration::new(Method::Ellipsoid, model, plan.clone(), &options.output_unit, &options.source)
    };
    let solution = Solution {
        calibration,
        residuals,
        parameter_names: super::lsq::parameter_names(ModelKind::Linear),
        covariance: Some(covariance_rows),
        warnings,
        saturated: Vec::new(),
        closed_form_bias: None,
    };
    Ok(FreeFit { solution, worst, passes })
}

//! Checks shared by the fuzz targets.
//!
//! The core promises two things on any input: it never panics, and no NaN or infinity reaches an
//! `Ok` value. libFuzzer catches the first by itself. The functions here turn the second into a
//! panic, so a non-finite number in any output is a finding like a crash.

use accelcal::plan::{Plan, Rig};
use accelcal::raw::SampleBlock;
use accelcal::raw::reader::{ColumnRef, Delimiter, RateSource, ReadOptions, TimeSource};
use accelcal::solve::{Calibration, Solution};
use accelcal::{Plateau, SensorModel};

/// Panics when `value` is NaN or infinite; `what` says where it was found.
pub fn finite(what: &str, value: f64) {
    assert!(value.is_finite(), "{what} is not finite: {value}");
}

pub fn finite_all(what: &str, values: &[f64]) {
    for (i, &v) in values.iter().enumerate() {
        assert!(v.is_finite(), "{what}[{i}] is not finite: {v}");
    }
}

pub fn check_block(block: &SampleBlock) {
    let n = block.channels[0].len();
    for (i, channel) in block.channels.iter().enumerate() {
        assert_eq!(channel.len(), n, "channel {i} has {} samples, channel 0 has {n}", channel.len());
        finite_all("sample", channel);
    }
    assert!(block.time_s.is_empty() || block.time_s.len() == n, "time column length differs");
    assert!(block.labels.is_empty() || block.labels.len() == n, "label column length differs");
    finite_all("time", &block.time_s);
}

pub fn check_plateau(plateau: &Plateau) {
    finite("plateau set point", plateau.set_g);
    finite_all("plateau mean", &plateau.mean);
    if let Some(std) = plateau.std {
        finite_all("plateau std", &std);
        for s in std {
            assert!(s >= 0.0, "negative standard deviation {s}");
        }
    }
    if let Some(span) = plateau.span {
        assert!(span.start <= span.end, "span starts after it ends: {span:?}");
        if let Some(t) = span.start_time_s {
            finite("span start time", t);
        }
        if let Some(t) = span.end_time_s {
            finite("span end time", t);
        }
    }
}

pub fn check_plan(plan: &Plan) {
    finite("plan gravity", plan.rig.gravity_m_s2());
    if let Rig::Centrifuge(c) = &plan.rig {
        finite("plan radius", c.radius_m);
        for p in &c.element_positions_m {
            finite_all("element position", p);
        }
    }
    for position in &plan.positions {
        finite_all("plan step", &position.steps_g);
    }
}

pub fn check_model(model: &SensorModel) {
    finite_all("bias", &model.bias);
    for row in &model.matrix {
        finite_all("matrix", row);
    }
    if let Some(k2) = model.second_order {
        finite_all("second order", &k2);
    }
}

pub fn check_calibration(calibration: &Calibration) {
    check_model(&calibration.model);
    finite("calibration gravity", calibration.gravity_m_s2);
    if let Some(u) = &calibration.uncertainty {
        finite_all("uncertainty bias", &u.bias);
        for row in &u.matrix {
            finite_all("uncertainty matrix", row);
        }
        if let Some(k2) = u.second_order {
            finite_all("uncertainty second order", &k2);
        }
    }
    finite("residual rms", calibration.fit.residual_rms);
    if let Some(chi2) = calibration.fit.chi2_dof {
        finite("chi2/dof", chi2);
    }
    finite("condition", calibration.fit.condition);
    check_plan(&calibration.plan);
}

pub fn check_solution(solution: &Solution) {
    check_calibration(&solution.calibration);
    for r in &solution.residuals {
        finite_all("residual", &r.residual);
        if let Some(n) = r.normalized {
            finite_all("normalized residual", &n);
        }
    }
    for w in &solution.warnings {
        assert!(!w.contains("NaN") && !w.contains("inf"), "a warning shows a non-finite number: {w}");
    }
    for excluded in &solution.calibration.fit.excluded {
        if let accelcal::solve::ExclusionReason::Outlier { studentized } = excluded.reason {
            finite_all("studentized residual", &[studentized]);
        }
    }
    if let Some(bias) = &solution.closed_form_bias {
        finite_all("closed-form bias", bias);
    }
    if let Some(cov) = &solution.covariance {
        assert_eq!(cov.len(), solution.parameter_names.len(), "covariance size differs from the names");
        for row in cov {
            assert_eq!(row.len(), solution.parameter_names.len(), "covariance is not square");
            finite_all("covariance", row);
        }
    }
}

/// Splits `data` into chunks whose sizes come from `sizes` (cycled; 0 is read as 1), so the fuzzer
/// explores every way a stream can be cut.
pub fn chunks<'a>(data: &'a [u8], sizes: &[u16]) -> Vec<&'a [u8]> {
    let mut out = Vec::new();
    let mut rest = data;
    let mut i = 0;
    while !rest.is_empty() {
        let size = if sizes.is_empty() { rest.len() } else { usize::from(sizes[i % sizes.len()]).max(1) };
        let (head, tail) = rest.split_at(size.min(rest.len()));
        out.push(head);
        rest = tail;
        i += 1;
    }
    out
}

/// A preset plan picked by one byte.
pub fn plan_from_byte(byte: u8) -> Plan {
    if byte % 2 == 0 { accelcal::plan::centrifuge12() } else { accelcal::plan::tumble6() }
}

/// Chunk sizes from one seed byte: a fixed size for small seeds, a repeating irregular pattern above.
pub fn chunk_sizes(seed: u8) -> Vec<u16> {
    match seed {
        0 => Vec::new(),
        1..=64 => vec![u16::from(seed)],
        _ => {
            let mut state = u32::from(seed).wrapping_mul(2654435761);
            (0..7)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 17;
                    state ^= state << 5;
                    (state % 300) as u16 + 1
                })
                .collect()
        }
    }
}

/// Read options from two bytes, covering every knob of [`ReadOptions`].
pub fn read_options(a: u8, b: u8) -> ReadOptions {
    let delimiter = match a & 7 {
        1 => Some(Delimiter::Comma),
        2 => Some(Delimiter::Tab),
        3 => Some(Delimiter::Semicolon),
        4 => Some(Delimiter::Whitespace),
        _ => None,
    };
    let header = match (a >> 3) & 3 {
        1 => Some(true),
        2 => Some(false),
        _ => None,
    };
    let decimal_comma = match (a >> 5) & 3 {
        1 => Some(true),
        2 => Some(false),
        _ => None,
    };
    let columns = match b & 3 {
        1 => vec![ColumnRef::Index(2), ColumnRef::Index(3), ColumnRef::Index(4)],
        2 => ["ux", "uy", "uz"].iter().map(|n| ColumnRef::Name(n.to_string())).collect(),
        3 => vec![ColumnRef::Index(1), ColumnRef::Index(1), ColumnRef::Index(9)],
        _ => Vec::new(),
    };
    let time = match (b >> 2) & 7 {
        1 => TimeSource::Rate(100.0),
        2 => TimeSource::None,
        3 => TimeSource::Column(ColumnRef::Index(1)),
        4 => TimeSource::Column(ColumnRef::Name("time_ms".to_string())),
        5 => TimeSource::Rate(f64::MIN_POSITIVE),
        _ => TimeSource::Auto,
    };
    let label = match (b >> 5) & 3 {
        1 => Some(ColumnRef::Index(5)),
        2 => Some(ColumnRef::Name("label".to_string())),
        _ => None,
    };
    let angular_rate = match (a >> 7) & 1 {
        1 => RateSource::Column(ColumnRef::Index(5)),
        _ => RateSource::Auto,
    };
    ReadOptions { delimiter, header, decimal_comma, columns, time, label, angular_rate, ..ReadOptions::default() }
}

/// Solver options (method and model, auto included) picked by one byte.
pub fn solve_options(pick: u8) -> accelcal::solve::SolveOptions {
    use accelcal::solve::{Method, ModelChoice, ModelKind, SolveOptions};
    let method = Method::ALL[usize::from(pick / 2) % Method::ALL.len()];
    let model = match (pick >> 6) & 3 {
        1 => ModelChoice::Fixed(ModelKind::Quadratic),
        2 => ModelChoice::Auto,
        _ => ModelChoice::Fixed(ModelKind::Linear),
    };
    SolveOptions { method, model, ..SolveOptions::default() }
}

/// Runs the solver (method and model picked by `pick`) and checks its solution when it gives one.
pub fn solve_all(plan: &Plan, plateaus: &[Plateau], pick: u8) {
    if let Ok(solution) = accelcal::solve::calibrate(plan, plateaus, &solve_options(pick)) {
        check_solution(&solution);
    }
}

/// Bytes packed as a permalink's payload: raw DEFLATE, then unpadded base64url.
pub fn pack_link(bytes: &[u8]) -> String {
    use base64::Engine;
    let deflated = miniz_oxide::deflate::compress_to_vec(bytes, 6);
    base64::engine::general_purpose::URL_SAFE_NO_PAD.encode(deflated)
}

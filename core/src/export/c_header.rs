//! A C header for firmware: the calibration as `static const double` arrays and a compensation function.
//!
//! The header holds the bias `U0`, the matrix `K`, its inverse, and `K2` when the model is quadratic,
//! each number printed as the shortest decimal that reads back to the same `f64` (a correctly rounding
//! `strtod`, as in glibc, gives the identical bits). It carries no date, so the same calibration always
//! gives the same file. The compensation function is `static inline`, C99, and needs no library:
//! `a = K⁻¹(U − U0)`, then for a quadratic model the fixed-point steps `a ← K⁻¹(U − U0 − K2∘a²)`,
//! which contract by about `2·|K2ᵢ·aᵢ| / |Kᵢᵢ|` per step (below 0.02 at 100 g for the paper's sensor).
//!
//! A calibration with a thermal model ([`crate::solve::thermal`]) gets a different header
//! ([`write_c_header_of`]): the polynomial coefficients of every parameter in `T − T_ref` (degree 0
//! to 3, zero above each group's chosen degree), `T_ref`, the calibrated range, and
//! `PREFIX_compensate_at(u, temperature_c, a)`, which evaluates each polynomial by Horner's rule,
//! inverts `K(T)` and compensates as above. It returns `PREFIX_TEMPERATURE_INSIDE` (0) inside the
//! calibrated range (with the core's margin of [`SAME_TEMPERATURE_C`]), `PREFIX_TEMPERATURE_BELOW` or
//! `PREFIX_TEMPERATURE_ABOVE` outside it (then `a` holds the extrapolated polynomials' compensation,
//! which the calibration does not cover), and `PREFIX_COMPENSATION_FAILED` for an input or
//! temperature that is not finite or a singular `K(T)` (then `a` is zero). That header has no
//! `PREFIX_compensate` and no top-level bias and matrix: those are one model over all temperatures,
//! and firmware built against them would apply it at every temperature without a word.

use crate::calibration::ModelKind;
use crate::formats::calibration_json::CalibrationExtras;
use crate::solve::Calibration;
use crate::solve::thermal::{GROUPS, MAX_DEGREE, SAME_TEMPERATURE_C, ThermalModel};
use crate::{AXIS_NAMES, Error, Mat3, Result, Vec3};
use std::fmt::Write;

/// Identifier prefix used by [`write_c_header`].
pub const DEFAULT_PREFIX: &str = "accelcal";

/// Fixed-point steps the quadratic compensation takes.
pub const QUADRATIC_STEPS: usize = 12;

/// The header with the default prefix (`accelcal_bias`, `accelcal_compensate`...).
pub fn write_c_header(calibration: &Calibration) -> Result<String> {
    write_c_header_with_prefix(calibration, DEFAULT_PREFIX)
}

/// The header with a comment giving the standard uncertainty (k = 1) of a compensated reading along
/// each axis at a few inputs, from the budget's full covariance (issue 9); without a budget, the
/// comment says that the uncertainty is not known.
pub fn write_c_header_with_budget(
    calibration: &Calibration,
    budget: Option<&crate::uncertainty::UncertaintyBudget>,
) -> Result<String> {
    let mut text = write_c_header(calibration)?;
    let mut comment =
        String::from("/* Uncertainty of a compensated reading a (g), k = 1, from the calibration alone\n");
    match budget {
        Some(b) => {
            let range = crate::uncertainty::calibrated_range(&calibration.plan);
            let _ = writeln!(comment, " * ({}).", comment_text(&b.scope.statement()));
            let _ = writeln!(
                comment,
                " * Input along one axis (g) -> u(a) on that axis (g); beyond the calibrated range it is extrapolated."
            );
            for axis in 0..3 {
                let top = range[axis].max(1.0);
                let mut cells = Vec::new();
                for factor in [0.0, 0.5, 1.0, 1.5] {
                    let mut input = [0.0; 3];
                    input[axis] = factor * top;
                    let u = crate::uncertainty::compensated_uncertainty(
                        &calibration.model,
                        &b.covariance,
                        input,
                    )?;
                    let mark = if factor > 1.0 { " (extrapolated)" } else { "" };
                    cells.push(format!("{} g: {:.2e}{mark}", factor * top, u[axis]));
                }
                let _ = writeln!(comment, " *   {}: {}", AXIS_NAMES[axis], cells.join(", "));
            }
        }
        None => {
            let _ = writeln!(comment, " * is not known: the calibration carries no uncertainty budget.");
        }
    }
    comment.push_str(" */\n");
    match text.find("*/\n") {
        Some(end) => text.insert_str(end + 3, &format!("\n{comment}")),
        None => text.insert_str(0, &comment),
    }
    Ok(text)
}

/// The header of a calibration and its extras: with a thermal model, the thermal header (see the
/// module documentation) with the reading uncertainty over input and temperature; otherwise
/// [`write_c_header_with_budget`]. Front ends holding a record call this one.
pub fn write_c_header_of(calibration: &Calibration, extras: &CalibrationExtras) -> Result<String> {
    match &extras.thermal {
        Some(thermal) => write_thermal_c_header(calibration, thermal, DEFAULT_PREFIX),
        None => write_c_header_with_budget(calibration, extras.budget.as_ref()),
    }
}

/// The thermal header (see the module documentation) with identifiers starting with `prefix`.
pub fn write_thermal_c_header(
    calibration: &Calibration,
    thermal: &ThermalModel,
    prefix: &str,
) -> Result<String> {
    check_identifier(prefix)?;
    let quadratic = thermal.model == crate::calibration::ModelKind::Quadratic;
    let (low, high) = thermal.range_c;
    let numbers = [thermal.reference_c, low, high, calibration.gravity_m_s2];
    let coefficients: Vec<f64> =
        (0..3).flat_map(|c| (0..5).flat_map(move |r| thermal.polynomial(c, r))).collect();
    if !numbers.iter().chain(&coefficients).all(|v| v.is_finite()) {
        return Err(Error::invalid("thermal model", "contains a value that is not finite"));
    }
    // The model must be invertible over its range, where firmware will use it.
    for t in [low, thermal.reference_c, high] {
        thermal
            .model_at(t)
            .inverse_matrix()
            .map_err(|error| error.context(format!("thermal model at {t} °C")))?;
    }
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_thermal_header(&mut out, calibration, thermal, prefix, quadratic);
    Ok(out)
}

fn write_thermal_header(
    out: &mut String,
    calibration: &Calibration,
    thermal: &ThermalModel,
    prefix: &str,
    quadratic: bool,
) -> std::fmt::Result {
    let unit = comment_text(&calibration.output_unit);
    let guard = format!("{}_CALIBRATION_H", prefix.to_ascii_uppercase());
    let upper = prefix.to_ascii_uppercase();
    let (low, high) = thermal.range_c;
    let terms = MAX_DEGREE + 1;
    let model_line = format!(
        "Model at temperature T (degC): U = K(T)*a + U0(T){}",
        if quadratic { " + K2(T).*a.^2 (own axis)" } else { "" }
    );
    write_preamble(out, calibration, " with a thermal model", thermal.model, &unit, &model_line)?;
    writeln!(out, " *   Each coefficient is c(T) = c[0] + c[1]*dT + c[2]*dT^2 + c[3]*dT^3, dT = T - T_ref,")?;
    writeln!(out, " *   evaluated by Horner's rule; c[d] is zero above the group's degree.")?;
    writeln!(
        out,
        " * T_ref = {} degC. Calibrated range: {} to {} degC (the plateaus' temperatures: {}).",
        thermal.reference_c,
        low,
        high,
        comment_text(
            &thermal
                .temperatures_c
                .iter()
                .map(|t| crate::session::trimmed(*t, 2))
                .collect::<Vec<_>>()
                .join(", ")
        )
    )?;
    let groups = if quadratic { 4 } else { 3 };
    let degrees: Vec<String> = (0..groups).map(|g| format!("{} {}", GROUPS[g], thermal.degrees[g])).collect();
    writeln!(out, " * Degrees: {}.", degrees.join(", "))?;
    writeln!(
        out,
        " * {prefix}_compensate_at returns {upper}_TEMPERATURE_INSIDE within the range (and {} degC beyond",
        SAME_TEMPERATURE_C
    )?;
    writeln!(
        out,
        " * it); outside, {upper}_TEMPERATURE_BELOW or _ABOVE, with a extrapolated from the polynomials, which"
    )?;
    writeln!(out, " * the calibration does not cover: do not use it as a calibrated reading.")?;
    writeln!(
        out,
        " * There is no {prefix}_compensate: this calibration is applied at a temperature, never at one fixed."
    )?;
    writeln!(out, " */")?;
    write_thermal_uncertainty(out, thermal)?;
    writeln!(out, "#ifndef {guard}")?;
    writeln!(out, "#define {guard}")?;
    writeln!(out)?;
    writeln!(out, "#define {upper}_TEMPERATURE_INSIDE 0")?;
    writeln!(out, "#define {upper}_TEMPERATURE_BELOW 1")?;
    writeln!(out, "#define {upper}_TEMPERATURE_ABOVE 2")?;
    writeln!(out, "#define {upper}_COMPENSATION_FAILED 3")?;
    writeln!(out)?;
    writeln!(out, "/* T_ref (degC). */")?;
    writeln!(out, "static const double {prefix}_thermal_reference_c = {};", number(thermal.reference_c))?;
    writeln!(out)?;
    writeln!(out, "/* The calibrated range (degC): the lowest and highest plateau temperature. */")?;
    writeln!(
        out,
        "static const double {prefix}_thermal_range_c[2] = {{ {}, {} }};",
        number(low),
        number(high)
    )?;
    writeln!(out)?;
    writeln!(out, "/* The margin (degC) beyond the range still counted inside, as accelcal's own check. */")?;
    writeln!(out, "static const double {prefix}_thermal_margin_c = {};", number(SAME_TEMPERATURE_C))?;
    writeln!(out)?;
    writeln!(out, "/* U0(T): [output axis][degree] ({unit}/degC^d). */")?;
    writeln!(out, "static const double {prefix}_thermal_bias[3][{terms}] = {{")?;
    for (c, name) in AXIS_NAMES.iter().enumerate() {
        writeln!(out, "    {}, /* output {name} */", coefficient_list(&thermal.polynomial(c, 0)))?;
    }
    writeln!(out, "}};")?;
    writeln!(out)?;
    writeln!(out, "/* K(T): [output axis][input axis][degree] ({unit}/g/degC^d). */")?;
    writeln!(out, "static const double {prefix}_thermal_matrix[3][3][{terms}] = {{")?;
    for (c, name) in AXIS_NAMES.iter().enumerate() {
        writeln!(out, "    {{ /* output {name} */")?;
        for (j, input) in AXIS_NAMES.iter().enumerate() {
            writeln!(
                out,
                "        {}, /* input {input} */",
                coefficient_list(&thermal.polynomial(c, j + 1))
            )?;
        }
        writeln!(out, "    }},")?;
    }
    writeln!(out, "}};")?;
    if quadratic {
        writeln!(out)?;
        writeln!(
            out,
            "/* K2(T): own-axis second-order coefficient, [output axis][degree] ({unit}/g^2/degC^d). */"
        )?;
        writeln!(out, "static const double {prefix}_thermal_second_order[3][{terms}] = {{")?;
        for (c, name) in AXIS_NAMES.iter().enumerate() {
            writeln!(out, "    {}, /* output {name} */", coefficient_list(&thermal.polynomial(c, 4)))?;
        }
        writeln!(out, "}};")?;
    }
    writeln!(out)?;
    writeln!(out, "/* 1 g in m/s^2. */")?;
    writeln!(out, "static const double {prefix}_gravity_m_s2 = {};", number(calibration.gravity_m_s2))?;
    writeln!(out)?;
    let terms = terms.to_string();
    let (max_degree, below_max) = (MAX_DEGREE.to_string(), (MAX_DEGREE - 1).to_string());
    let names = [
        ("{prefix}", prefix),
        ("{upper}", upper.as_str()),
        ("{unit}", unit.as_str()),
        ("{terms}", terms.as_str()),
        ("{max_degree}", max_degree.as_str()),
        ("{below_max}", below_max.as_str()),
    ];
    for line in THERMAL_FUNCTIONS_C.lines().chain([""]) {
        let line = match line.strip_prefix("?quadratic ") {
            Some(rest) if quadratic => rest,
            Some(_) => continue,
            None => line,
        };
        if line == "@inverse_steps" {
            write_inverse_steps(out, "inverse", "k2", quadratic)?;
            continue;
        }
        let filled = names.iter().fold(line.to_string(), |text, (name, value)| text.replace(name, value));
        writeln!(out, "{filled}")?;
    }
    writeln!(out, "#endif /* {guard} */")?;
    Ok(())
}

/// The thermal header's functions, in C: `{name}` stands for a value, a line starting `?quadratic `
/// is kept only for a quadratic model, and `@inverse_steps` is [`write_inverse_steps`].
const THERMAL_FUNCTIONS_C: &str = r"/* One coefficient at dT = T - T_ref, by Horner's rule. */
static inline double {prefix}_thermal_polynomial(const double c[{terms}], double dt)
{
    double value = c[{max_degree}];
    int d;
    for (d = {below_max}; d >= 0; --d) {
        value = value * dt + c[d];
    }
    return value;
}

/* Compensates one sample at temperature_c (degC): output u ({unit}) to specific force a (g).
 * Returns {upper}_TEMPERATURE_INSIDE, _BELOW or _ABOVE (a extrapolated, not covered by the
 * calibration), or {upper}_COMPENSATION_FAILED (a set to zero). */
static inline int {prefix}_compensate_at(const double u[3], double temperature_c, double a[3])
{
    double dt = temperature_c - {prefix}_thermal_reference_c;
    double bias[3], k[3][3], inverse[3][3], d[3], det;
?quadratic     double k2[3];
    int i, j;
    for (i = 0; i < 3; ++i) {
        a[i] = 0.0;
    }
    /* x - x is zero only for a finite x (no libm needed). */
    if (!(temperature_c - temperature_c == 0.0) || !(u[0] - u[0] == 0.0) || !(u[1] - u[1] == 0.0) || !(u[2] - u[2] == 0.0)) {
        return {upper}_COMPENSATION_FAILED;
    }
    for (i = 0; i < 3; ++i) {
        bias[i] = {prefix}_thermal_polynomial({prefix}_thermal_bias[i], dt);
?quadratic         k2[i] = {prefix}_thermal_polynomial({prefix}_thermal_second_order[i], dt);
        for (j = 0; j < 3; ++j) {
            k[i][j] = {prefix}_thermal_polynomial({prefix}_thermal_matrix[i][j], dt);
        }
    }
    /* K(T)^-1 by cofactors. */
    inverse[0][0] = k[1][1] * k[2][2] - k[1][2] * k[2][1];
    inverse[0][1] = k[0][2] * k[2][1] - k[0][1] * k[2][2];
    inverse[0][2] = k[0][1] * k[1][2] - k[0][2] * k[1][1];
    inverse[1][0] = k[1][2] * k[2][0] - k[1][0] * k[2][2];
    inverse[1][1] = k[0][0] * k[2][2] - k[0][2] * k[2][0];
    inverse[1][2] = k[0][2] * k[1][0] - k[0][0] * k[1][2];
    inverse[2][0] = k[1][0] * k[2][1] - k[1][1] * k[2][0];
    inverse[2][1] = k[0][1] * k[2][0] - k[0][0] * k[2][1];
    inverse[2][2] = k[0][0] * k[1][1] - k[0][1] * k[1][0];
    det = k[0][0] * inverse[0][0] + k[0][1] * inverse[1][0] + k[0][2] * inverse[2][0];
    if (!(det != 0.0) || !(det - det == 0.0)) {
        return {upper}_COMPENSATION_FAILED;
    }
    for (i = 0; i < 3; ++i) {
        d[i] = u[i] - bias[i];
        for (j = 0; j < 3; ++j) {
            inverse[i][j] /= det;
        }
    }
@inverse_steps
    if (!(a[0] - a[0] == 0.0) || !(a[1] - a[1] == 0.0) || !(a[2] - a[2] == 0.0)) {
        a[0] = a[1] = a[2] = 0.0;
        return {upper}_COMPENSATION_FAILED;
    }
    if (temperature_c < {prefix}_thermal_range_c[0] - {prefix}_thermal_margin_c) {
        return {upper}_TEMPERATURE_BELOW;
    }
    if (temperature_c > {prefix}_thermal_range_c[1] + {prefix}_thermal_margin_c) {
        return {upper}_TEMPERATURE_ABOVE;
    }
    return {upper}_TEMPERATURE_INSIDE;
}
";

/// The comment on the compensated reading's uncertainty over input and temperature.
fn write_thermal_uncertainty(out: &mut String, thermal: &ThermalModel) -> std::fmt::Result {
    writeln!(out)?;
    writeln!(out, "/* Uncertainty of a compensated reading a (g), k = 1, from the thermal model alone")?;
    writeln!(out, " * ({}).", comment_text(&thermal.uncertainty_statement()))?;
    writeln!(out, " * 1 g along one axis -> u(a) on that axis (g), at temperatures across the range:")?;
    for (t, name) in reading_temperatures(thermal) {
        let mut cells = Vec::new();
        for axis in 0..3 {
            let mut input = [0.0; 3];
            input[axis] = 1.0;
            let output = thermal.model_at(t).output(input);
            match thermal.reading_uncertainty(output, t) {
                Ok(u) => cells.push(format!("{} {:.2e}", AXIS_NAMES[axis], u[axis])),
                Err(_) => cells.push(format!("{} not available", AXIS_NAMES[axis])),
            }
        }
        writeln!(out, " *   {t} degC{name}: {}", cells.join(", "))?;
    }
    writeln!(out, " */")?;
    writeln!(out)
}

/// The temperatures the reading uncertainty is stated at: the range's ends and `T_ref` (when inside),
/// with a label.
pub fn reading_temperatures(thermal: &ThermalModel) -> Vec<(f64, &'static str)> {
    let (low, high) = thermal.range_c;
    let mut out = vec![(low, " (lowest)")];
    if thermal.reference_c > low && thermal.reference_c < high {
        out.push((thermal.reference_c, " (T_ref)"));
    }
    if high > low {
        out.push((high, " (highest)"));
    }
    out
}

fn coefficient_list(values: &[f64]) -> String {
    let shown: Vec<String> = values.iter().map(|v| number(*v)).collect();
    format!("{{ {} }}", shown.join(", "))
}

/// The header with identifiers starting with `prefix`, which must be a C identifier.
pub fn write_c_header_with_prefix(calibration: &Calibration, prefix: &str) -> Result<String> {
    check_identifier(prefix)?;
    let model = &calibration.model;
    let inverse = model.inverse_matrix()?;
    let check = |name: &str, values: &[f64]| -> Result<()> {
        if values.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(Error::invalid(name, "contains a value that is not finite"))
        }
    };
    check("bias", &model.bias)?;
    check("matrix", model.matrix.as_flattened())?;
    check("inverse matrix", inverse.as_flattened())?;
    if let Some(k2) = &model.second_order {
        check("second-order coefficients", k2)?;
    }
    if !calibration.gravity_m_s2.is_finite() {
        return Err(Error::invalid("gravity", "is not finite"));
    }
    let unit = comment_text(&calibration.output_unit);
    let guard = format!("{}_CALIBRATION_H", prefix.to_ascii_uppercase());
    let quadratic = model.second_order.is_some();
    let mut out = String::new();
    // Writing to a String cannot fail.
    let _ = write_header(&mut out, calibration, prefix, &unit, &guard, &inverse, quadratic);
    Ok(out)
}

fn write_header(
    out: &mut String,
    calibration: &Calibration,
    prefix: &str,
    unit: &str,
    guard: &str,
    inverse: &Mat3,
    quadratic: bool,
) -> std::fmt::Result {
    let model = &calibration.model;
    let model_line = format!("Model: U = K*a + U0{}", if quadratic { " + K2.*a.^2 (own axis)" } else { "" });
    write_preamble(out, calibration, "", calibration.model_kind(), unit, &model_line)?;
    let rms = calibration.fit.residual_rms;
    let rms = if rms.is_finite() { format!("{rms} {unit}") } else { "not available".to_string() };
    writeln!(out, " * Fit: residual RMS {rms}, {} plateaus", calibration.fit.plateaus)?;
    writeln!(out, " */")?;
    writeln!(out, "#ifndef {guard}")?;
    writeln!(out, "#define {guard}")?;
    writeln!(out)?;
    writeln!(out, "/* U0: output at zero input ({unit}). */")?;
    writeln!(out, "static const double {prefix}_bias[3] = {};", vector(&model.bias))?;
    writeln!(out)?;
    writeln!(out, "/* K: output per g ({unit}/g). */")?;
    writeln!(out, "static const double {prefix}_matrix[3][3] = {};", matrix(&model.matrix))?;
    writeln!(out)?;
    writeln!(out, "/* K^-1: g per {unit}. */")?;
    writeln!(out, "static const double {prefix}_inverse[3][3] = {};", matrix(inverse))?;
    if let Some(k2) = &model.second_order {
        writeln!(out)?;
        writeln!(out, "/* K2: own-axis second-order coefficient ({unit}/g^2). */")?;
        writeln!(out, "static const double {prefix}_second_order[3] = {};", vector(k2))?;
    }
    writeln!(out)?;
    writeln!(out, "/* 1 g in m/s^2. */")?;
    writeln!(out, "static const double {prefix}_gravity_m_s2 = {};", number(calibration.gravity_m_s2))?;
    writeln!(out)?;
    writeln!(out, "/* Compensates one sample: output u ({unit}) to specific force a (g). */")?;
    writeln!(out, "static inline void {prefix}_compensate(const double u[3], double a[3])")?;
    writeln!(out, "{{")?;
    writeln!(out, "    double d[3];")?;
    writeln!(out, "    int i;")?;
    writeln!(out, "    for (i = 0; i < 3; ++i) {{")?;
    writeln!(out, "        d[i] = u[i] - {prefix}_bias[i];")?;
    writeln!(out, "    }}")?;
    write_inverse_steps(out, &format!("{prefix}_inverse"), &format!("{prefix}_second_order"), quadratic)?;
    writeln!(out, "}}")?;
    writeln!(out)?;
    writeln!(out, "#endif /* {guard} */")?;
    Ok(())
}

/// The header comment's opening lines, shared by the fixed and the thermal header: what made it,
/// from what, the units and the model equation with its conventions.
fn write_preamble(
    out: &mut String,
    calibration: &Calibration,
    kind: &str,
    model: ModelKind,
    unit: &str,
    model_line: &str,
) -> std::fmt::Result {
    writeln!(out, "/* Accelerometer calibration{kind}, generated by accelcal.")?;
    writeln!(out, " *")?;
    writeln!(out, " * Method: {}, model: {}", calibration.method, model.name())?;
    writeln!(out, " * Source: {}", comment_text(&calibration.source))?;
    writeln!(out, " * Plan: {}", comment_text(&calibration.plan.name))?;
    writeln!(
        out,
        " * Output unit: {unit}; input unit: g (1 g = {} m/s^2)",
        number(calibration.gravity_m_s2)
    )?;
    writeln!(out, " * {model_line}")?;
    writeln!(
        out,
        " *   a: specific force along the sensor axes x, y, z (g); U: the three outputs ({unit})."
    )?;
    writeln!(out, " *   K is row-major: row = output axis, column = input axis (K[0][1] is k_yx).")
}

/// The shortest decimal that reads back to the same `f64`, in C syntax.
fn number(value: f64) -> String {
    format!("{value:e}")
}

fn vector(values: &Vec3) -> String {
    format!("{{ {}, {}, {} }}", number(values[0]), number(values[1]), number(values[2]))
}

fn matrix(m: &Mat3) -> String {
    let rows: Vec<String> = m
        .iter()
        .zip(AXIS_NAMES)
        .map(|(row, name)| format!("    {}, /* output {name} */", vector(row)))
        .collect();
    format!("{{\n{}\n}}", rows.join("\n"))
}

/// Text safe inside a C block comment: printable ASCII only, no comment terminator.
fn comment_text(text: &str) -> String {
    let cleaned: String =
        text.chars().map(|c| if c.is_ascii_graphic() || c == ' ' { c } else { '?' }).collect();
    cleaned.replace("*/", "* /").replace("/*", "/ *")
}

fn check_identifier(prefix: &str) -> Result<()> {
    let mut chars = prefix.chars();
    let valid = matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        && prefix.len() <= 48;
    if valid {
        Ok(())
    } else {
        Err(Error::invalid("prefix", format!("{prefix:?} is not a C identifier of at most 48 characters")))
    }
}

/// Reads back the numbers of one `static const double NAME...` initializer (for tests and tools).
pub fn parse_array(header: &str, name: &str) -> Option<Vec<f64>> {
    let start = header.find(&format!("static const double {name}"))?;
    let rest = &header[start..];
    let body_start = rest.find('=')? + 1;
    let body_end = rest.find(';')?;
    let body = rest.get(body_start..body_end)?;
    let mut values = Vec::new();
    for line in body.lines() {
        let line = line.split("/*").next().unwrap_or("");
        for token in line.split(|c: char| c == ',' || c == '{' || c == '}' || c.is_whitespace()) {
            if !token.is_empty() {
                values.push(token.parse().ok()?);
            }
        }
    }
    Some(values)
}

/// The C that sets `a = K⁻¹ d` from the arrays named `inverse` and, for a quadratic model, takes the
/// fixed-point steps with the second-order array named `second_order`.
fn write_inverse_steps(
    out: &mut String,
    inverse: &str,
    second_order: &str,
    quadratic: bool,
) -> std::fmt::Result {
    let apply =
        |v: &str| format!("{inverse}[i][0] * {v}[0] + {inverse}[i][1] * {v}[1] + {inverse}[i][2] * {v}[2]");
    writeln!(out, "    for (i = 0; i < 3; ++i) {{")?;
    writeln!(out, "        a[i] = {};", apply("d"))?;
    writeln!(out, "    }}")?;
    if quadratic {
        writeln!(out, "    {{")?;
        writeln!(out, "        /* Fixed-point steps a = K^-1 (U - U0 - K2.*a.^2). */")?;
        writeln!(out, "        double r[3];")?;
        writeln!(out, "        int step;")?;
        writeln!(out, "        for (step = 0; step < {QUADRATIC_STEPS}; ++step) {{")?;
        writeln!(out, "            for (i = 0; i < 3; ++i) {{")?;
        writeln!(out, "                r[i] = d[i] - {second_order}[i] * a[i] * a[i];")?;
        writeln!(out, "            }}")?;
        writeln!(out, "            for (i = 0; i < 3; ++i) {{")?;
        writeln!(out, "                a[i] = {};", apply("r"))?;
        writeln!(out, "            }}")?;
        writeln!(out, "        }}")?;
        writeln!(out, "    }}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_comment_gives_the_reading_uncertainty() {
        let (solution, extras) = crate::export::test_support::budgeted_fit(&crate::plan::centrifuge12(), 1);
        let budget = extras.budget.unwrap();
        let text = write_c_header_with_budget(&solution.calibration, Some(&budget)).unwrap();
        assert!(text.contains("Uncertainty of a compensated reading"), "{text}");
        assert!(text.contains(crate::uncertainty::TYPE_A_ONLY));
        assert!(text.contains("(extrapolated)"));
        let u0 = crate::uncertainty::compensated_uncertainty(
            &solution.calibration.model,
            &budget.covariance,
            [0.0; 3],
        )
        .unwrap();
        assert!(text.contains(&format!(" *   x: 0 g: {:.2e}", u0[0])), "{text}");
        let none = write_c_header_with_budget(&solution.calibration, None).unwrap();
        assert!(none.contains("is not known"));
    }
    use crate::export::test_support;

    fn check(name: &str, header: &str, expected: &[f64]) {
        let values = parse_array(header, name).unwrap_or_else(|| panic!("{name} missing"));
        assert_eq!(values.len(), expected.len(), "{name}");
        for (got, want) in values.iter().zip(expected) {
            assert_eq!(got.to_bits(), want.to_bits(), "{name}: {got} vs {want}");
        }
    }

    #[test]
    fn numbers_read_back_bit_exact() {
        let mut calibration = test_support::calibration();
        calibration.model.bias[1] = 1.0 / 3.0;
        calibration.model.matrix[2][0] = -0.0;
        calibration.model.matrix[0][1] = 5e-324;
        let header = write_c_header(&calibration).unwrap();
        let model = &calibration.model;
        check("accelcal_bias", &header, &model.bias);
        check("accelcal_matrix", &header, model.matrix.as_flattened());
        check("accelcal_inverse", &header, model.inverse_matrix().unwrap().as_flattened());
        check("accelcal_second_order", &header, &model.second_order.unwrap());
        check("accelcal_gravity_m_s2", &header, &[9.797]);
        assert!(header.contains("Method: lsq, model: quadratic"));
        assert!(header.contains("static inline void accelcal_compensate(const double u[3], double a[3])"));
        assert_eq!(write_c_header(&calibration).unwrap(), header, "not deterministic");
    }

    /// The thermal header holds the model's polynomials bit for bit, T_ref and the range, and no
    /// fixed-temperature compensation; a thermal model that is not finite is refused.
    #[test]
    fn the_thermal_header_holds_the_polynomials() {
        let calibration = test_support::calibration();
        let thermal = crate::solve::thermal::example_model();
        let header = write_thermal_c_header(&calibration, &thermal, "imu").unwrap();
        let bias: Vec<f64> = (0..3).flat_map(|c| thermal.polynomial(c, 0)).collect();
        check("imu_thermal_bias", &header, &bias);
        let thermal_ref = &thermal;
        let matrix: Vec<f64> =
            (0..3).flat_map(|c| (1..4).flat_map(move |r| thermal_ref.polynomial(c, r))).collect();
        check("imu_thermal_matrix", &header, &matrix);
        check("imu_thermal_reference_c", &header, &[25.0]);
        check("imu_thermal_range_c", &header, &[-20.0, 70.0]);
        assert!(header.contains("static inline int imu_compensate_at("));
        assert!(!header.contains("imu_compensate(") && !header.contains("second_order"));
        assert!(header.contains("#define IMU_TEMPERATURE_ABOVE 2"));
        assert!(header.contains(" *   70 degC (highest): x "), "{header}");
        let extras = CalibrationExtras { thermal: Some(thermal.clone()), ..CalibrationExtras::default() };
        assert!(write_c_header_of(&calibration, &extras).unwrap().contains("accelcal_compensate_at("));
        let plain = write_c_header_of(&calibration, &CalibrationExtras::default()).unwrap();
        assert!(plain.contains("accelcal_compensate(") && !plain.contains("compensate_at"));
        let mut broken = thermal;
        broken.channels[1].values[1] = f64::INFINITY;
        let error = write_thermal_c_header(&calibration, &broken, "imu").unwrap_err().to_string();
        assert!(error.contains("thermal model"), "{error}");
    }

    #[test]
    fn linear_model_has_no_second_order_array() {
        let mut calibration = test_support::calibration();
        calibration.model.second_order = None;
        let header = write_c_header_with_prefix(&calibration, "imu0").unwrap();
        assert!(!header.contains("second_order"));
        assert!(header.contains("#ifndef IMU0_CALIBRATION_H") && header.contains("imu0_compensate"));
    }

    #[test]
    fn comments_cannot_be_closed_by_user_text() {
        let mut calibration = test_support::calibration();
        calibration.source = "evil */ int x; /* \n#define".to_string();
        let header = write_c_header(&calibration).unwrap();
        let comment_end = header.find("*/").unwrap();
        assert!(header[..comment_end].contains("evil * / int x; / * ?#define"), "{header}");
    }

    #[test]
    fn bad_input_is_refused() {
        let mut calibration = test_support::calibration();
        assert!(write_c_header_with_prefix(&calibration, "1abc").is_err());
        assert!(write_c_header_with_prefix(&calibration, "a-b").is_err());
        assert!(write_c_header_with_prefix(&calibration, "").is_err());
        calibration.model.matrix[1] = calibration.model.matrix[0];
        assert!(write_c_header(&calibration).unwrap_err().to_string().contains("singular"));
        let mut calibration = test_support::calibration();
        calibration.model.bias[0] = f64::NAN;
        assert!(write_c_header(&calibration).unwrap_err().to_string().contains("bias"));
        let mut calibration = test_support::calibration();
        calibration.fit.residual_rms = f64::NAN;
        let header = write_c_header(&calibration).unwrap();
        assert!(!header.contains("NaN") && header.contains("residual RMS not available"));
    }
}

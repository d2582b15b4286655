//! Parameter values with unit suffixes on the command line (`--set gamma=2deg`, `k_B=20kN/m`).

/// (suffix, dimension, factor to the SI unit of that dimension).
const UNITS: &[(&str, &str, f64)] = &[
    ("rad", "angle", 1.0),
    ("deg", "angle", std::f64::consts::PI / 180.0),
    ("°", "angle", std::f64::consts::PI / 180.0),
    ("m", "length", 1.0),
    ("cm", "length", 0.01),
    ("mm", "length", 0.001),
    ("kg", "mass", 1.0),
    ("g", "mass", 0.001),
    ("s", "time", 1.0),
    ("ms", "time", 0.001),
    ("N/m", "stiffness", 1.0),
    ("kN/m", "stiffness", 1000.0),
    ("N", "force", 1.0),
    ("kN", "force", 1000.0),
    ("J", "energy", 1.0),
    ("kJ", "energy", 1000.0),
    ("m/s^2", "acceleration", 1.0),
    ("m/s", "speed", 1.0),
    ("cm/s", "speed", 0.01),
    ("mm/s", "speed", 0.001),
    ("rad/s", "angular rate", 1.0),
    ("deg/s", "angular rate", std::f64::consts::PI / 180.0),
    ("°/s", "angular rate", std::f64::consts::PI / 180.0),
    ("%", "ratio", 0.01),
    ("1", "ratio", 1.0),
];

fn dimension(unit: &str) -> Option<(&'static str, f64)> {
    let u = unit.trim();
    if u.is_empty() {
        return Some(("ratio", 1.0));
    }
    UNITS
        .iter()
        .find(|(s, _, _)| *s == u)
        .map(|(_, d, f)| (*d, *f))
}

/// Parses `text` (a number with an optional unit suffix) as a value in `unit`, the unit the
/// spec declares for the parameter.
pub fn parse_value(text: &str, unit: &str) -> Result<f64, String> {
    let t = text.trim();
    let split = t
        .char_indices()
        .find(|&(i, c)| {
            !(c.is_ascii_digit()
                || c == '.'
                || c == '+'
                || c == '-'
                || ((c == 'e' || c == 'E') && is_exponent(t, i)))
        })
        .map(|(i, _)| i)
        .unwrap_or(t.len());
    let (num, suffix) = (t[..split].trim(), t[split..].trim());
    let v: f64 = num
        .parse()
        .map_err(|_| format!("`{text}` is not a number (optionally with a unit, e.g. 2deg)"))?;
    if !v.is_finite() {
        return Err(format!("`{text}` is not a finite number"));
    }
    if suffix.is_empty() {
        return Ok(v);
    }
    if suffix == unit.trim() {
        return Ok(v);
    }
    let (sd, sf) =
        dimension(suffix).ok_or_else(|| format!("unknown unit `{suffix}` in `{text}`"))?;
    let (pd, pf) =
        dimension(unit).ok_or_else(|| format!("`{suffix}` cannot be converted to `{unit}`"))?;
    if sd != pd {
        return Err(format!(
            "`{suffix}` is not a unit of {pd} (the parameter is in `{unit}`)"
        ));
    }
    Ok(v * sf / pf)
}

fn is_exponent(t: &str, i: usize) -> bool {
    let before = t[..i]
        .chars()
        .last()
        .is_some_and(|c| c.is_ascii_digit() || c == '.');
    let after = t[i + 1..]
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit() || c == '-' || c == '+');
    before && after
}

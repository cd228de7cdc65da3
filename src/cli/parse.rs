//! The command line's value parsers: each turns one flag's text into its
//! value or says in one sentence what was expected.
use crate::domain::Exposure;

/// `AxB` with both numbers in 1..=max; `form` names the two for messages.
fn parse_pair(s: &str, form: &str, max: u32) -> std::result::Result<(u32, u32), String> {
    let parse = |v: &str| v.trim().parse::<u32>().ok().filter(|&n| (1..=max).contains(&n));
    match s.split_once(['x', 'X']).map(|(a, b)| (parse(a), parse(b))) {
        Some((Some(a), Some(b))) => Ok((a, b)),
        _ => Err(format!("expected {form} with both numbers in 1..={max}, got '{s}'")),
    }
}

/// `WxH`, both in 1..=16384.
pub fn parse_size(s: &str) -> std::result::Result<(u32, u32), String> {
    parse_pair(s, "WxH", 16384)
}

/// `NxM` interleaving pattern: N columns by M rows, both in 1..=64.
pub fn parse_pattern(s: &str) -> std::result::Result<(u32, u32), String> {
    parse_pair(s, "NxM", 64)
}

pub(super) fn parse_positive_f32(s: &str) -> std::result::Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("expected a positive finite number, got '{s}'")),
    }
}

/// An ISM map's side: a power of two from 4 to 64 (its pull-push pyramid
/// halves it down to one texel).
pub(super) fn parse_ism_size(s: &str) -> std::result::Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if (4..=64).contains(&n) && n.is_power_of_two() => Ok(n),
        _ => Err(format!("expected a power of two from 4 to 64, got '{s}'")),
    }
}

/// The ground truth's samples per pixel: 2..=2^20 (one sample estimates
/// no standard error, and the run states its own).
pub(super) fn parse_spp(s: &str) -> std::result::Result<u32, String> {
    match s.parse::<u32>() {
        Ok(n) if (2..=1 << 20).contains(&n) => Ok(n),
        Ok(1) => Err("one sample per pixel gives no estimate of the ground truth's own error; give 2 or more".into()),
        _ => Err(format!("expected a number of samples per pixel in 2..={}, got '{s}'", 1 << 20)),
    }
}

/// A count that is chosen for the run unless given: `auto` (None) or a number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AutoCount(pub Option<u32>);

/// `--ism-points`: auto, or 1..=2^24.
pub(super) fn parse_ism_points(s: &str) -> std::result::Result<AutoCount, String> {
    let max = crate::passes::ism::MAX_POINTS;
    match s {
        "auto" => Ok(AutoCount(None)),
        _ => match s.parse::<u32>() {
            Ok(n) if (1..=max).contains(&n) => Ok(AutoCount(Some(n))),
            _ => Err(format!("expected 'auto' or a number of points in 1..={max}, got '{s}'")),
        },
    }
}

/// `--ism-threads-per-vpl`: auto, 1 or 64.
pub(super) fn parse_ism_threads(s: &str) -> std::result::Result<AutoCount, String> {
    match s {
        "auto" => Ok(AutoCount(None)),
        "1" => Ok(AutoCount(Some(1))),
        "64" => Ok(AutoCount(Some(64))),
        _ => Err(format!("expected 'auto', 1 or 64, got '{s}'")),
    }
}

pub(super) fn parse_exposure(s: &str) -> std::result::Result<Exposure, String> {
    if s == "auto" {
        Ok(Exposure::Auto)
    } else {
        parse_positive_f32(s).map(Exposure::Fixed).map_err(|e| format!("{e} or 'auto'"))
    }
}

pub(super) fn parse_nonneg_f32(s: &str) -> std::result::Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("expected a finite number ≥ 0, got '{s}'")),
    }
}

/// `FRAME:KEY`: a key press the viewer acts on at frame FRAME (scripted runs).
pub(super) fn parse_press(s: &str) -> std::result::Result<(u32, String), String> {
    match s.split_once(':') {
        Some((f, k)) if f.trim().parse::<u32>().is_ok() && !k.is_empty() => Ok((f.trim().parse().unwrap(), k.to_string())),
        _ => Err(format!("expected FRAME:KEY (e.g. 10:b), got '{s}'")),
    }
}

/// `FRAME:WxH`: a window resize the viewer asks for at frame FRAME.
pub(super) fn parse_resize(s: &str) -> std::result::Result<(u32, (u32, u32)), String> {
    let (f, size) = s.split_once(':').ok_or_else(|| format!("expected FRAME:WxH (e.g. 15:640x400), got '{s}'"))?;
    let f = f.trim().parse::<u32>().map_err(|_| format!("expected FRAME:WxH, got '{s}'"))?;
    Ok((f, parse_size(size)?))
}

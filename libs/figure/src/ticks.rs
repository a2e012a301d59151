//! Axis ticks at "nice" values (1, 2 or 5 times a power of ten) and their labels.

/// The step of at most `max_ticks` ticks over [lo, hi]: the smallest of 1, 2, 5 × 10^k
/// that is at least (hi − lo)/(max_ticks − 1). `None` for an empty or non-finite range.
pub fn nice_step(lo: f64, hi: f64, max_ticks: usize) -> Option<f64> {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) || max_ticks < 2 {
        return None;
    }
    let raw = span / (max_ticks - 1) as f64;
    let power = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * power).find(|&s| s >= raw * (1.0 - 1e-12))
}

/// Tick values k·step inside [lo, hi] (within a hair of the ends), ascending.
pub fn nice_ticks(lo: f64, hi: f64, max_ticks: usize) -> Vec<f64> {
    let Some(step) = nice_step(lo, hi, max_ticks) else { return Vec::new() };
    let eps = step * 1e-9;
    let first = ((lo - eps) / step).ceil() as i64;
    let last = ((hi + eps) / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick label with as many decimals as the step needs (step 0.5 → one decimal,
/// step 5 → none); never "-0".
pub fn format_tick(value: f64, step: f64) -> String {
    let decimals = if step > 0.0 && step.is_finite() { (-(step.log10() + 1e-9).floor()).max(0.0) as usize } else { 2 };
    let text = format!("{value:.decimals$}");
    if text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        text.trim_start_matches('-').to_string()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_inside() {
        assert_eq!(nice_ticks(0.0, 10.0, 6), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(nice_ticks(-0.27, 0.33, 5), vec![-0.2, 0.0, 0.2]);
        assert_eq!(nice_step(-0.27, 0.33, 5), Some(0.2));
        assert_eq!(nice_ticks(3.0, 47.0, 6), vec![10.0, 20.0, 30.0, 40.0]);
        assert!(nice_ticks(1.0, 1.0, 5).is_empty());
        assert!(nice_ticks(0.0, f64::NAN, 5).is_empty());
    }

    #[test]
    fn labels_have_the_decimals_of_the_step() {
        assert_eq!(format_tick(12.5, 0.5), "12.5");
        assert_eq!(format_tick(20.0, 5.0), "20");
        assert_eq!(format_tick(-1e-17, 0.1), "0.0");
        assert_eq!(format_tick(-0.3, 0.1), "-0.3");
        assert_eq!(format_tick(0.04, 0.02), "0.04");
    }
}

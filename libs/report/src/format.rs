//! Number formatting and Markdown/CSV helpers shared by the case and cohort writers.
//! Strains are fractions shown in percent with one decimal (as the paper's Table 4),
//! distances in mm with two decimals, Dice with three. Non-finite numbers show as "n/a";
//! "-0.0" is never printed.

use vt_strain::Statistic;

/// `value` with `decimals` decimals; NaN/∞ → "n/a"; negative zero after rounding → "0…".
pub fn fixed(value: f64, decimals: usize) -> String {
    if !value.is_finite() {
        return "n/a".to_string();
    }
    let text = format!("{value:.decimals$}");
    match text.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => text,
    }
}

/// A fraction in percent, one decimal: 0.1234 → "12.3".
pub fn pct(fraction: f64) -> String {
    fixed(100.0 * fraction, 1)
}

/// Millimetres with two decimals.
pub fn mm(value: f64) -> String {
    fixed(value, 2)
}

/// "mean [min, max]" in percent.
pub fn stat_pct(s: &Statistic) -> String {
    format!("{} [{}, {}]", pct(s.mean), pct(s.min), pct(s.max))
}

/// "mean (min & max)" in percent, the paper's Table 4 style.
pub fn stat_pct_paper(s: &Statistic) -> String {
    format!("{} ({} & {})", pct(s.mean), pct(s.min), pct(s.max))
}

/// The paper's names for our group keys ("adult-trileaflet" → "Adult trileaflet").
pub fn group_name(group: &str) -> String {
    match group {
        "adult-trileaflet" => "Adult trileaflet".into(),
        "adult-bicuspid" => "Adult bicuspid".into(),
        "pediatric" => "Pediatric".into(),
        other => other.to_string(),
    }
}

/// The paper's names for our modality keys ("tee" → "4D TEE").
pub fn modality_name(modality: &str) -> String {
    match modality {
        "tee" => "4D TEE".into(),
        "ct" => "4D CT".into(),
        other => other.to_string(),
    }
}

/// A Markdown table cell: pipes escaped, line breaks flattened.
pub fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace(['\r', '\n'], " ")
}

/// A Markdown table from a header and rows; `numeric` columns are right-aligned.
pub fn table(header: &[&str], numeric: &[bool], rows: &[Vec<String>]) -> String {
    let mut out = format!("| {} |\n|", header.iter().map(|h| cell(h)).collect::<Vec<_>>().join(" | "));
    for n in 0..header.len() {
        out.push_str(if numeric.get(n).copied().unwrap_or(false) { "---:|" } else { "---|" });
    }
    out.push('\n');
    for row in rows {
        out.push_str(&format!("| {} |\n", row.iter().map(|c| cell(c)).collect::<Vec<_>>().join(" | ")));
    }
    out
}

/// A CSV field (RFC 4180): quoted when it holds a comma, quote or line break.
pub fn csv_field(text: &str) -> String {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text.to_string()
    }
}

/// A number for CSV: shortest round-trip form; empty when absent or not finite.
pub fn csv_number(value: Option<f64>) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v}"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_and_never_show_negative_zero() {
        assert_eq!(pct(0.12345), "12.3");
        assert_eq!(pct(0.12351), "12.4");
        assert_eq!(pct(-0.0004), "0.0");
        assert_eq!(pct(-0.0251), "-2.5");
        assert_eq!(mm(2.34567), "2.35");
        assert_eq!(mm(f64::NAN), "n/a");
        assert_eq!(fixed(-0.0, 3), "0.000");
        let s = Statistic { mean: 0.031, min: -0.1234, max: 0.2222 };
        assert_eq!(stat_pct(&s), "3.1 [-12.3, 22.2]");
        assert_eq!(stat_pct_paper(&s), "3.1 (-12.3 & 22.2)");
    }

    #[test]
    fn tables_and_csv_escape_their_cells() {
        let t = table(&["a", "b"], &[false, true], &[vec!["x|y".into(), "1\n2".into()]]);
        assert_eq!(t, "| a | b |\n|---|---:|\n| x\\|y | 1 2 |\n");
        assert_eq!(csv_field("plain"), "plain");
        assert_eq!(csv_field("say \"hi\", ok"), "\"say \"\"hi\"\", ok\"");
        assert_eq!(csv_number(Some(0.1)), "0.1");
        assert_eq!(csv_number(Some(f64::INFINITY)), "");
        assert_eq!(csv_number(None), "");
    }
}

//! UTC times as the DDS Security documents write them (`YYYY-MM-DDTHH:MM:SS`, XSD dateTime without zone =
//! UTC) and as Unix seconds. Civil-from-days and its inverse after H. Hinnant's algorithms (proleptic
//! Gregorian calendar), so no date crate is needed for these two conversions.

use std::time::{SystemTime, UNIX_EPOCH};

/// Seconds since 1970-01-01T00:00:00Z now (before 1970 counts as 0: no clock here is that wrong).
pub fn now_unix() -> i64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0, |d| d.as_secs() as i64)
}

/// `2026-12-15T04:12:48` for Unix seconds (UTC).
pub fn format_xsd(unix: i64) -> String {
    let days = unix.div_euclid(86_400);
    let secs = unix.rem_euclid(86_400);
    let (y, m, d) = civil_from_days(days);
    format!("{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}", secs / 3600, secs / 60 % 60, secs % 60)
}

/// Reads `YYYY-MM-DDTHH:MM:SS` with an optional `Z` or `±hh:mm` zone (absent = UTC) into Unix seconds.
pub fn parse_xsd(text: &str) -> Option<i64> {
    let text = text.trim();
    let (main, offset) = split_zone(text)?;
    let b = main.as_bytes();
    if b.len() != 19 || b[4] != b'-' || b[7] != b'-' || b[10] != b'T' || b[13] != b':' || b[16] != b':' {
        return None;
    }
    let num = |range: std::ops::Range<usize>| main.get(range)?.parse::<i64>().ok();
    let (y, m, d) = (num(0..4)?, num(5..7)?, num(8..10)?);
    let (hh, mm, ss) = (num(11..13)?, num(14..16)?, num(17..19)?);
    if !(1..=12).contains(&m) || !(1..=31).contains(&d) || hh > 23 || mm > 59 || ss > 60 {
        return None;
    }
    Some(days_from_civil(y, m, d) * 86_400 + hh * 3600 + mm * 60 + ss - offset)
}

/// The main part and the zone offset in seconds.
fn split_zone(text: &str) -> Option<(&str, i64)> {
    if let Some(main) = text.strip_suffix('Z') {
        return Some((main, 0));
    }
    if text.len() > 19 {
        let (main, zone) = text.split_at(19);
        let sign = match zone.as_bytes().first()? {
            b'+' => 1,
            b'-' => -1,
            _ => return None,
        };
        let (h, m) = zone.get(1..)?.split_once(':')?;
        return Some((main, sign * (h.parse::<i64>().ok()? * 3600 + m.parse::<i64>().ok()? * 60)));
    }
    Some((text, 0))
}

fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y.rem_euclid(400);
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_dates() {
        assert_eq!(format_xsd(0), "1970-01-01T00:00:00");
        // 2000-02-29 12:34:56 UTC = 951827696 (a leap day in a century leap year).
        assert_eq!(format_xsd(951_827_696), "2000-02-29T12:34:56");
        assert_eq!(parse_xsd("2000-02-29T12:34:56"), Some(951_827_696));
        assert_eq!(parse_xsd("2000-02-29T12:34:56Z"), Some(951_827_696));
        assert_eq!(parse_xsd("2000-02-29T14:34:56+02:00"), Some(951_827_696));
        assert_eq!(parse_xsd("2038-01-19T03:14:08"), Some(1 << 31));
        for bad in ["2000-13-01T00:00:00", "2000-02-29 12:34:56", "x", "2000-02-29T12:34"] {
            assert_eq!(parse_xsd(bad), None, "{bad}");
        }
    }

    #[test]
    fn round_trip_over_four_centuries() {
        for unix in (-12_000_000_000_i64..12_000_000_000).step_by(86_400 * 37 + 3601) {
            assert_eq!(parse_xsd(&format_xsd(unix)), Some(unix), "{unix}");
        }
    }
}

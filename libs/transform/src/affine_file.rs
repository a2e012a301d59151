//! Affine files: Greedy/c3d RAS 4x4 text `.mat` and ITK transform files (LPS).
//!
//! A `.mat` holds the 4x4 matrix M (one row per line, space separated) with
//! `[ras_moving; 1] = M · [ras_fixed; 1]` (GREEDY_NOTES §1.9) — exactly [`Affine`].
//!
//! An ITK `AffineTransform_double_3_3` / `MatrixOffsetTransformBase_double_3_3` maps a
//! fixed LPS point to the moving LPS point, `p ↦ L (p − c) + c + t` with
//! `Parameters: L (9, row-major) t (3)` and `FixedParameters: c (3)`. With
//! F = diag(−1, −1, 1) (RAS ↔ LPS, its own inverse) the RAS matrix is
//! `A = F L F`, `b = F (t + c − L c)`: entries (0,2), (1,2), (2,0), (2,1) and the x, y
//! translations change sign (Greedy's `MapITKTransformToRASMatrix`).

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::{Matrix3, Matrix4, Vector3};

use crate::{Affine, TransformError};

const ITK_MAGIC: &str = "#Insight Transform File";
/// ITK transform types holding a full 3D matrix + offset.
const ITK_AFFINE_TYPES: [&str; 4] = [
    "AffineTransform_double_3_3",
    "AffineTransform_float_3_3",
    "MatrixOffsetTransformBase_double_3_3",
    "MatrixOffsetTransformBase_float_3_3",
];

fn file_error(path: &Path, message: impl Into<String>) -> TransformError {
    TransformError::File { path: path.to_path_buf(), message: message.into() }
}

fn read_text(path: &Path) -> Result<String, TransformError> {
    std::fs::read_to_string(path).map_err(|e| file_error(path, format!("cannot read: {e}")))
}

/// Reads an affine from a `.mat` (RAS 4x4) or an ITK transform file, recognised by its
/// first line `#Insight Transform File`.
pub fn read_affine(path: impl AsRef<Path>) -> Result<Affine, TransformError> {
    let path = path.as_ref();
    parse_affine(&read_text(path)?, path)
}

/// [`read_affine`] of a file's text held in memory; `name` is only used in messages.
pub fn parse_affine(text: &str, name: impl AsRef<Path>) -> Result<Affine, TransformError> {
    let path = name.as_ref();
    if text.trim_start().starts_with(ITK_MAGIC) {
        parse_itk(path, text)
    } else {
        parse_mat(path, text)
    }
}

/// Reads a Greedy/c3d `.mat` file: 4 lines of 4 numbers (blank lines and any spacing
/// ignored), the last row `0 0 0 1`.
pub fn read_mat(path: impl AsRef<Path>) -> Result<Affine, TransformError> {
    let path = path.as_ref();
    parse_mat(path, &read_text(path)?)
}

fn parse_numbers(path: &Path, line_no: usize, text: &str) -> Result<Vec<f64>, TransformError> {
    text.split_whitespace()
        .map(|w| match w.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(file_error(path, format!("line {line_no}: \"{w}\" is not a finite number"))),
        })
        .collect()
}

fn parse_mat(path: &Path, text: &str) -> Result<Affine, TransformError> {
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let line_no = n + 1;
        if rows.len() == 4 {
            return Err(file_error(path, format!("line {line_no}: text after the 4 matrix rows")));
        }
        let values = parse_numbers(path, line_no, line)?;
        if values.len() != 4 {
            return Err(file_error(
                path,
                format!("line {line_no}: {} numbers, expected 4 (one matrix row)", values.len()),
            ));
        }
        rows.push((line_no, values));
    }
    if rows.len() != 4 {
        return Err(file_error(path, format!("{} matrix rows, expected 4", rows.len())));
    }
    let mut matrix = Matrix4::zeros();
    for (r, (_, values)) in rows.iter().enumerate() {
        for (c, v) in values.iter().enumerate() {
            matrix[(r, c)] = *v;
        }
    }
    let (line_no, last) = &rows[3];
    if last.iter().zip([0.0, 0.0, 0.0, 1.0]).any(|(a, b)| (a - b).abs() > 1e-9) {
        return Err(file_error(path, format!("line {line_no}: last row is {last:?}, expected 0 0 0 1")));
    }
    matrix[(3, 3)] = 1.0;
    Ok(Affine { matrix })
}

fn parse_itk(path: &Path, text: &str) -> Result<Affine, TransformError> {
    let mut kind: Option<(usize, String)> = None;
    let mut parameters: Option<(usize, Vec<f64>)> = None;
    let mut fixed: Option<(usize, Vec<f64>)> = None;
    for (n, line) in text.lines().enumerate() {
        let line_no = n + 1;
        let Some((key, value)) = line.split_once(':') else { continue };
        match key.trim() {
            "Transform" => {
                if let Some((first, _)) = &kind {
                    return Err(file_error(
                        path,
                        format!("line {line_no}: a second transform (the first is on line {first}); composite ITK files are not supported"),
                    ));
                }
                kind = Some((line_no, value.trim().to_string()));
            }
            "Parameters" => parameters = Some((line_no, parse_numbers(path, line_no, value)?)),
            "FixedParameters" => fixed = Some((line_no, parse_numbers(path, line_no, value)?)),
            _ => {}
        }
    }
    let (kind_line, kind) = kind.ok_or_else(|| file_error(path, "no \"Transform:\" line"))?;
    if !ITK_AFFINE_TYPES.contains(&kind.as_str()) {
        return Err(file_error(
            path,
            format!("line {kind_line}: transform type {kind} is not supported, expected one of {ITK_AFFINE_TYPES:?}"),
        ));
    }
    let (p_line, p) = parameters.ok_or_else(|| file_error(path, "no \"Parameters:\" line"))?;
    if p.len() != 12 {
        return Err(file_error(
            path,
            format!("line {p_line}: {} parameters, expected 12 (3x3 matrix + translation)", p.len()),
        ));
    }
    let centre = match fixed {
        None => Vector3::zeros(),
        Some((_, c)) if c.is_empty() => Vector3::zeros(),
        Some((_, c)) if c.len() == 3 => Vector3::new(c[0], c[1], c[2]),
        Some((line, c)) => {
            return Err(file_error(path, format!("line {line}: {} fixed parameters, expected 3 (the centre)", c.len())))
        }
    };
    let lps_linear = Matrix3::from_row_slice(&p[..9]);
    let lps_offset = Vector3::new(p[9], p[10], p[11]) + centre - lps_linear * centre;
    Ok(lps_to_ras(&Affine::from_parts(&lps_linear, &lps_offset)))
}

/// F M F with F = diag(−1, −1, 1, 1): converts an LPS point map to RAS and back.
pub fn lps_to_ras(affine: &Affine) -> Affine {
    let f = Matrix4::from_diagonal(&nalgebra::Vector4::new(-1.0, -1.0, 1.0, 1.0));
    Affine { matrix: f * affine.matrix * f }
}

/// Shortest text that reads back to the same f64.
fn number(v: f64) -> String {
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{v}")
}

/// Writes a Greedy/c3d `.mat` (4 rows, space separated, exact round trip).
pub fn write_mat(path: impl AsRef<Path>, affine: &Affine) -> Result<(), TransformError> {
    let path = path.as_ref();
    let mut text = String::new();
    for r in 0..4 {
        let row: Vec<String> = (0..4).map(|c| number(affine.matrix[(r, c)])).collect();
        let _ = writeln!(text, "{}", row.join(" "));
    }
    vt_atomic_file::write_bytes(path, text.as_bytes()).map_err(|e| file_error(path, format!("cannot write: {e}")))
}

/// Writes an ITK transform file (`AffineTransform_double_3_3`, LPS, centre 0) that
/// ITK-SNAP, Slicer and Greedy read as the same fixed → moving map.
pub fn write_itk(path: impl AsRef<Path>, affine: &Affine) -> Result<(), TransformError> {
    let path = path.as_ref();
    let lps = lps_to_ras(affine);
    let (l, t) = (lps.linear(), lps.translation());
    let mut params: Vec<String> =
        (0..3).flat_map(|r| (0..3).map(move |c| (r, c))).map(|(r, c)| number(l[(r, c)])).collect();
    params.extend(t.iter().map(|v| number(*v)));
    let text = format!(
        "{ITK_MAGIC} V1.0\n#Transform 0\nTransform: AffineTransform_double_3_3\nParameters: {}\nFixedParameters: 0 0 0\n",
        params.join(" ")
    );
    vt_atomic_file::write_bytes(path, text.as_bytes()).map_err(|e| file_error(path, format!("cannot write: {e}")))
}

//! Continuum strain of a parametrised surface from its metric tensors (PHANTOM §2.4).

use nalgebra::Matrix2;

use crate::{StrainError, StrainMeasures};

/// Strain from the reference metric G and the current metric g of a surface
/// parametrised by (a, b) (e.g. G = [[X_a·X_a, X_a·X_b], [X_b·X_a, X_b·X_b]]).
///
/// The tensor is expressed in the orthonormal frame e1 = X_a/|X_a|, e2 ⟂ e1 in the
/// tangent plane (e2 on the side of X_b), which is DESIGN §3's frame when the first
/// parameter is the circumferential one. With M = the reference basis [X_a X_b] in
/// that frame (built from G alone) the deformation gradient is F = m·M⁻¹, so
/// C = M⁻ᵀ g M⁻¹; its invariants equal those of the mixed tensor G⁻¹g of §2.4.
pub fn strain_from_metrics(big_g: &Matrix2<f64>, small_g: &Matrix2<f64>) -> Result<StrainMeasures, StrainError> {
    if !big_g.iter().chain(small_g.iter()).all(|x| x.is_finite()) {
        return Err(StrainError::NonFinite { what: "metric tensors" });
    }
    check_positive(big_g, "G (reference)")?;
    check_positive(small_g, "g (current)")?;
    let len_a = big_g[(0, 0)].sqrt();
    let det_g = big_g[(0, 0)] * big_g[(1, 1)] - big_g[(0, 1)] * big_g[(1, 0)];
    // Columns: X_a = (|X_a|, 0), X_b = (G12/|X_a|, sqrt(det G)/|X_a|).
    let basis = Matrix2::new(len_a, big_g[(0, 1)] / len_a, 0.0, det_g.sqrt() / len_a);
    let inv = basis.try_inverse().ok_or(StrainError::Metric {
        which: "G (reference)",
        values: [big_g[(0, 0)], big_g[(0, 1)], big_g[(1, 0)], big_g[(1, 1)]],
    })?;
    let c = inv.transpose() * small_g * inv;
    Ok(StrainMeasures::from_cauchy_green(c))
}

fn check_positive(m: &Matrix2<f64>, which: &'static str) -> Result<(), StrainError> {
    let det = m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
    let scale = m[(0, 0)].abs().max(m[(1, 1)].abs());
    if m[(0, 0)] <= 0.0 || m[(1, 1)] <= 0.0 || det <= 1e-14 * scale * scale {
        return Err(StrainError::Metric { which, values: [m[(0, 0)], m[(0, 1)], m[(1, 0)], m[(1, 1)]] });
    }
    Ok(())
}

//! Free-surface detection (thesis §4.2): a particle is on the free surface when its number density
//! falls below a fraction of the reference, `n_i < β n_ref` with `β = 0.8` and
//! `n_ref = max_i n_i` recomputed from the current particles.

/// Default detection fraction `β` (thesis: 0.8).
pub const DEFAULT_THRESHOLD: f64 = 0.8;

/// Result of a detection pass.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceInfo {
    /// The reference number density `n_ref = max_i n_i` \[1/m²\].
    pub n_ref: f64,
    /// Number of particles flagged.
    pub flagged: usize,
}

/// Flags `surface[i] = n[i] < threshold · max(n)` over the candidates (`candidate[i]` true:
/// fluid particles; walls and dummies are never surface). The reference is the maximum over
/// candidates only.
pub fn detect(n: &[f64], candidate: &[bool], threshold: f64, surface: &mut [bool]) -> SurfaceInfo {
    let n_ref = n
        .iter()
        .zip(candidate)
        .filter(|(_, &c)| c)
        .map(|(&v, _)| v)
        .fold(0.0_f64, f64::max);
    let mut flagged = 0;
    for ((s, &v), &c) in surface.iter_mut().zip(n).zip(candidate) {
        *s = c && v < threshold * n_ref;
        flagged += *s as usize;
    }
    SurfaceInfo { n_ref, flagged }
}

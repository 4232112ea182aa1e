//! The GGX lobe's directional albedo, for the ambient light's specular part (`--brdf ggx`).
//!
//! Under a uniform sky of radiance `L` a surface reflects `L · ∫ f cos θ dω` toward the eye. For
//! the Lambert part that is `L · albedo`, the ambient term relief has always had. For the GGX
//! lobe (Trowbridge-Reitz D, height-correlated Smith V, Schlick's F, as in the surface shader's `lighting.wgsl`) Schlick's
//! F is linear in F0, so the integral splits into `F0 · A + B` with two numbers that depend only
//! on `N·V` and the roughness (Karis 2013, "Real Shading in Unreal Engine 4", the "split sum"'s
//! second factor; for a uniform sky it is the whole answer, not an approximation):
//!
//! `A = ∫ D V (1 − (1 − V·H)⁵) N·L dω`, `B = ∫ D V (1 − V·H)⁵ N·L dω`.
//!
//! They are computed here by quadrature over half vectors distributed as D (Walter et al. 2007,
//! eq. 35–39), once per process, into the table the renderer samples ([`dfg_table`]).

use std::f64::consts::PI;
use std::sync::OnceLock;

/// The table's side. Entry `(i, j)` holds the integrals at `√(N·V) = i / (DFG_SIZE − 1)` and
/// roughness (`√α`) `j / (DFG_SIZE − 1)`, so its first and last texels are the domain's edges
/// and a bilinear sampler reads `x` at `(x (DFG_SIZE − 1) + 0.5) / DFG_SIZE` ([`dfg_coord`]).
/// The square root spreads the grazing views, where the integrals change fastest, over more
/// texels: 32² then interpolates them to within 1e-3 for `N·V ≥ 0.1` and 5e-3 below (tested).
pub const DFG_SIZE: usize = 32;

/// The Gauss-Legendre order of [`specular_albedo`] for each table entry: with it the table
/// keeps the bounds above against order 96 (tested); order 16 alone was up to 2e-3 off it at
/// grazing views (measured).
const TABLE_ORDER: usize = 24;

/// Where a bilinear sampler reads the table's value at `x` (√(N·V) or roughness, 0..=1): its
/// edge texels' centres hold 0 and 1.
pub fn dfg_coord(x: f64) -> f64 {
    (x.clamp(0.0, 1.0) * (DFG_SIZE - 1) as f64 + 0.5) / DFG_SIZE as f64
}

/// The Trowbridge-Reitz (GGX) distribution, `α²/(π((N·H)²(α²−1)+1)²)` (Walter et al. 2007, eq. 33).
pub fn ggx_d(nh: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    a2 / (PI * (nh * nh * (a2 - 1.0) + 1.0).powi(2))
}

/// The height-correlated Smith visibility `G₂ / (4 N·L N·V)` (Heitz 2014, "Understanding the
/// Masking-Shadowing Function", eq. 99, in the form of Lagarde and de Rousiers 2014).
pub fn smith_v(nl: f64, nv: f64, alpha: f64) -> f64 {
    let a2 = alpha * alpha;
    0.5 / (nl * (nv * nv * (1.0 - a2) + a2).sqrt() + nv * (nl * nl * (1.0 - a2) + a2).sqrt())
}

/// The `n`-point Gauss-Legendre rule on [0, 1]: nodes and weights (the Legendre polynomial's
/// roots by Newton's method from Tricomi's estimates).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                // P_n(x) and P_n'(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / dp;
                x -= step;
                if step.abs() < 1e-15 {
                    break;
                }
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            ((1.0 - x) / 2.0, w / 2.0)
        })
        .collect()
}

/// `(A, B)` of the module's integrals at `N·V = nv` (in (0, 1]) and GGX `alpha` (roughness²),
/// by `n`-point Gauss-Legendre quadrature over half vectors drawn from `D(H) N·H` by its
/// inverse CDF, `cos²θ_h = (1 − ξ) / (1 + (α² − 1) ξ)` (Walter et al. 2007, eq. 35–36), and
/// their azimuth φ on one side of the view's plane (the integrand is symmetric about it). Each
/// point's weight is the integrand over its density `D N·H / (4 V·H)`: `4 V N·L V·H / N·H`.
///
/// Random or low-discrepancy points converge slowly here (1024 Hammersley points were still 1e-2
/// off at medium roughness) because the integrand stops where the reflected light direction
/// goes under the horizon. That edge is solved for instead: `N·L > 0` where
/// `cos φ > c(ξ) = N·V (1/(2 cos θ_h) − cos θ_h) / (sin θ_v sin θ_h)`, which rises with ξ, so
/// the ξ with `c = −1` and `c = 1` split the domain into a part with every azimuth and a part
/// with `φ < acos c`, each integrated with smooth integrands (the second in a cosine
/// substitution that smooths the square-root ends of its azimuth range).
pub fn specular_albedo(nv: f64, alpha: f64, n: usize) -> (f64, f64) {
    let nv = nv.clamp(1e-4, 1.0);
    let sin_v = (1.0 - nv * nv).sqrt();
    // α = 0 would put every half vector at the normal (0/0 at ξ = 1); 1e-4 is a mirror to
    // within 1e-8.
    let alpha = alpha.max(1e-4);
    let a2 = alpha * alpha;
    let cos_h = |xi: f64| ((1.0 - xi) / (1.0 + (a2 - 1.0) * xi)).sqrt();
    // c(ξ), ±infinity where the light's side does not depend on the azimuth.
    let c = |xi: f64| {
        let ch = cos_h(xi);
        let num = nv * (0.5 / ch - ch);
        let den = sin_v * (1.0 - ch * ch).max(0.0).sqrt();
        if den > 0.0 {
            num / den
        } else if num < 0.0 {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        }
    };
    // The ξ where c crosses `target` (c rises from −∞ at ξ = 0 to +∞ at ξ = 1).
    let crossing = |target: f64| {
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if c(mid) < target {
                lo = mid
            } else {
                hi = mid
            }
        }
        0.5 * (lo + hi)
    };
    let (xi_all, xi_none) = (crossing(-1.0), crossing(1.0));
    let rule = gauss_legendre(n);
    // The integrand's (1 − Fc, Fc) parts, summed over the azimuths 0..phi_max at one ξ.
    let over_azimuths = |xi: f64, phi_max: f64| {
        let ch = cos_h(xi);
        let sh = (1.0 - ch * ch).max(0.0).sqrt();
        let (mut a, mut b) = (0.0, 0.0);
        for &(t, wt) in &rule {
            let phi = t * phi_max;
            let vh = sin_v * sh * phi.cos() + nv * ch;
            // L = reflect(−V, H).
            let nl = 2.0 * vh * ch - nv;
            if nl <= 0.0 || vh <= 0.0 {
                continue;
            }
            let w = 4.0 * smith_v(nl, nv, alpha) * nl * vh / ch * wt * phi_max;
            let fc = (1.0 - vh).powi(5);
            a += w * (1.0 - fc);
            b += w * fc;
        }
        (a, b)
    };
    let (mut a, mut b) = (0.0, 0.0);
    for &(t, wt) in &rule {
        // Every azimuth: ξ in [0, ξ_all].
        let (da, db) = over_azimuths(t * xi_all, PI);
        a += da * wt * xi_all;
        b += db * wt * xi_all;
        // Part of them: ξ = ξ_all + (ξ_none − ξ_all)(1 − cos πt)/2.
        let span = xi_none - xi_all;
        let xi = xi_all + span * 0.5 * (1.0 - (PI * t).cos());
        let dxi = span * 0.5 * PI * (PI * t).sin();
        let (da, db) = over_azimuths(xi, c(xi).clamp(-1.0, 1.0).acos());
        a += da * wt * dxi;
        b += db * wt * dxi;
    }
    // The density's 1/(2π) over all azimuths, of which the rule took half.
    (a / PI, b / PI)
}

/// The table of [`specular_albedo`] the renderer samples: `DFG_SIZE²` `(A, B)` pairs, row `j`
/// at roughness `j / (DFG_SIZE − 1)` (α its square), entry `i` at
/// `N·V = (i / (DFG_SIZE − 1))²`. Computed once per process (about 0.1 s in a release build).
pub fn dfg_table() -> &'static [[f32; 2]] {
    static TABLE: OnceLock<Vec<[f32; 2]>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let at = |i: usize| i as f64 / (DFG_SIZE - 1) as f64;
        (0..DFG_SIZE * DFG_SIZE)
            .map(|k| {
                let (nv, r) = (at(k % DFG_SIZE).powi(2), at(k / DFG_SIZE));
                let (a, b) = specular_albedo(nv, r * r, TABLE_ORDER);
                [a as f32, b as f32]
            })
            .collect()
    })
}

/// [`dfg_table`] read as the renderer's clamped bilinear sampler reads it, at `N·V = nv` and
/// roughness `r` (for tests and CPU-side checks of the picture).
pub fn dfg_lookup(nv: f64, r: f64) -> (f64, f64) {
    let t = dfg_table();
    let n = DFG_SIZE;
    // The texel-space position of dfg_coord's sampler coordinate.
    let coord = |x: f64| {
        let p = dfg_coord(x) * n as f64 - 0.5;
        let i = (p.floor().max(0.0) as usize).min(n - 2);
        (i, p - i as f64)
    };
    let ((i, fx), (j, fy)) = (coord(nv.max(0.0).sqrt()), coord(r));
    let at = |i: usize, j: usize, c: usize| t[j * n + i][c] as f64;
    let lerp = |a: f64, b: f64, f: f64| a + (b - a) * f;
    let c = |c| {
        lerp(
            lerp(at(i, j, c), at(i + 1, j, c), fx),
            lerp(at(i, j + 1, c), at(i + 1, j + 1, c), fx),
            fy,
        )
    };
    (c(0), c(1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `(A, B)` by brute force: the integrand over a midpoint grid of the hemisphere's
    /// directions (no importance sampling, no half vectors), for smooth-enough lobes.
    fn brute(nv: f64, alpha: f64) -> (f64, f64) {
        let v = glam::DVec3::new((1.0 - nv * nv).sqrt(), 0.0, nv);
        let (nt, np) = (800, 800);
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..nt {
            let theta = (i as f64 + 0.5) / nt as f64 * PI / 2.0;
            for j in 0..np {
                let phi = (j as f64 + 0.5) / np as f64 * 2.0 * PI;
                let l = glam::DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                let h = (l + v).normalize();
                let f = ggx_d(h.z, alpha) * smith_v(l.z, nv, alpha) * l.z;
                let dw = theta.sin() * (PI / 2.0 / nt as f64) * (2.0 * PI / np as f64);
                let fc = (1.0 - v.dot(h)).powi(5);
                a += f * (1.0 - fc) * dw;
                b += f * fc * dw;
            }
        }
        (a, b)
    }

    #[test]
    fn the_quadrature_matches_a_brute_force_integral() {
        for (nv, r) in [(0.9, 0.5), (0.5, 0.7), (0.2, 1.0), (0.7, 0.35)] {
            let (a, b) = specular_albedo(nv, r * r, 64);
            let (wa, wb) = brute(nv, r * r);
            assert!(
                (a - wa).abs() < 2e-3 && (b - wb).abs() < 2e-3,
                "N·V {nv}, roughness {r}: ({a}, {b}) against ({wa}, {wb})"
            );
        }
    }

    #[test]
    fn a_mirror_reflects_everything_and_no_lobe_more_than_everything() {
        // α → 0: a mirror, whose single direction has V·H = 1 at normal incidence (F = F0).
        let (a, b) = specular_albedo(1.0, 1e-3, 64);
        assert!((a - 1.0).abs() < 1e-3 && b.abs() < 1e-3, "({a}, {b})");
        // A + B is the lobe's albedo with F = 1: at most 1 (energy is lost to the single
        // scattering the model leaves out, most at high roughness and grazing views).
        for &[a, b] in dfg_table() {
            assert!(a >= 0.0 && b >= 0.0 && a + b <= 1.0 + 2e-3, "({a}, {b})");
        }
        let (a, b) = dfg_lookup(0.5, 1.0);
        let (sa, sb) = dfg_lookup(0.5, 0.1);
        assert!(
            a + b < sa + sb - 0.2,
            "rough {} against smooth {}",
            a + b,
            sa + sb
        );
    }

    #[test]
    fn the_table_interpolates_the_integrals() {
        for (nv, r, within) in [
            (0.83, 0.3, 1e-3),
            (0.41, 0.62, 1e-3),
            (0.97, 0.05, 1e-3),
            (0.12, 0.9, 1e-3),
            (0.6, 0.18, 1e-3),
            (0.99, 0.98, 1e-3),
            (0.03, 0.1, 5e-3),
            (0.05, 0.5, 5e-3),
        ] {
            let (a, b) = dfg_lookup(nv, r);
            let (wa, wb) = specular_albedo(nv, r * r, 96);
            assert!(
                (a - wa).abs() < within && (b - wb).abs() < within,
                "N·V {nv}, roughness {r}: table ({a}, {b}) against ({wa}, {wb})"
            );
        }
    }
}

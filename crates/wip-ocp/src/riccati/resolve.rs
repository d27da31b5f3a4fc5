//! The backward recursion's vector part alone, for a new right-hand side
//! of a factorised problem (the same matrices): `g̃`, the carried offsets
//! through the stored elimination, `m₀`, the reduced gradient, and with
//! `L` the feed-forward `k` and the cost-to-go's `p`. An interior point
//! uses it to try several barrier parameters at the price of one
//! factorisation.

use super::Factor;
use crate::lq::LqStage;

/// Stage `k`'s vectors from its own and the next stage's.
pub(super) fn backward_vectors(f: &mut Factor, stage: &LqStage, next: Option<&Factor>, delta: f64) {
    let (nu, nx) = (f.dims.nu, f.dims.nx);
    let n = nu + nx;
    let mut g = [0.0f64; 64];
    g[..n].copy_from_slice(stage.gradient.as_slice());
    let mut d = [0.0f64; 128];
    let own = f.own_rows;
    if delta > 0.0 {
        // The relaxed rows' penalty: g += Eᵀ e / δ.
        let e = &stage.equality;
        for r in 0..e.nrows() {
            let er = stage.equality_offset[r] / delta;
            for (j, gj) in g.iter_mut().enumerate().take(n) {
                *gj += e[(r, j)] * er;
            }
        }
    } else {
        d[..own].copy_from_slice(&stage.equality_offset.as_slice()[..own]);
    }
    if let Some(nf) = next {
        carry_vectors(stage, nf, &mut g, &mut d[own..], n);
    }
    let (gamma, rho) = (f.gamma, f.rho);
    if gamma > 0 {
        transform(f, &mut d[..gamma]);
        f.cv[..gamma - rho].copy_from_slice(&d[rho..gamma]);
    }
    let nb = nu - rho;
    let nr = nb + nx;
    let mut red_g = [0.0f64; 64];
    if rho == 0 {
        red_g[..n].copy_from_slice(&g[..n]);
    } else {
        reduced_gradient(f, &g, &mut red_g, n, nr);
    }
    // t = L⁻¹ r̂, p = q̂ − (L⁻¹Ŝ)ᵀ t, k = −L⁻ᵀ t.
    let mut t = [0.0f64; 64];
    for b in 0..nb {
        let mut v = red_g[b];
        for l in 0..b {
            v -= f.chol[b * nb + l] * t[l];
        }
        t[b] = v / f.chol[b * nb + b];
    }
    for i in 0..nx {
        let mut v = red_g[nb + i];
        for b in 0..nb {
            v -= f.ly[b * nx + i] * t[b];
        }
        f.pv[i] = v;
    }
    for b in (0..nb).rev() {
        let mut v = t[b];
        for l in b + 1..nb {
            v -= f.chol[l * nb + b] * (-f.ff[l]);
        }
        f.ff[b] = -v / f.chol[b * nb + b];
    }
}

/// `g += Fᵀ (P f + p)` of the next stage, and the carried rows' offsets `C f + c`.
fn carry_vectors(stage: &LqStage, nf: &Factor, g: &mut [f64], d: &mut [f64], n: usize) {
    let nx1 = nf.dims.nx;
    let off = stage.dynamics_offset.as_slice();
    let mut pfp = [0.0f64; 64];
    pfp[..nx1].copy_from_slice(&nf.pv);
    for (l, &fl) in off.iter().enumerate() {
        for (i, v) in pfp.iter_mut().enumerate().take(nx1) {
            *v += nf.p[l * nx1 + i] * fl;
        }
    }
    let fdata = stage.dynamics.as_slice();
    for (j, gj) in g.iter_mut().enumerate().take(n) {
        *gj += fdata[j * nx1..(j + 1) * nx1]
            .iter()
            .zip(&pfp[..nx1])
            .map(|(a, b)| a * b)
            .sum::<f64>();
    }
    for r in 0..nf.n_left() {
        let c = &nf.c[r * nx1..(r + 1) * nx1];
        d[r] = nf.cv[r] + c.iter().zip(off).map(|(a, b)| a * b).sum::<f64>();
    }
}

/// The stored elimination applied to the stacked offsets `d`: the rows'
/// scales, the swaps and the multipliers, then `m₀ = −U₁₁⁻¹ (Td)₁` into `M`'s
/// last column. `d` is left transformed.
fn transform(f: &mut Factor, d: &mut [f64]) {
    let (rho, gamma) = (f.rho, f.gamma);
    for (v, s) in d.iter_mut().zip(&f.row_scale) {
        *v *= s;
    }
    // P d, then L̃⁻¹ (P d): the multipliers are those of the rows' final places.
    for sx in 0..rho {
        d.swap(sx, f.row_swaps[sx]);
    }
    for sx in 0..rho {
        let ds = d[sx];
        for i in sx + 1..gamma {
            d[i] -= f.lmul[i * rho + sx] * ds;
        }
    }
    let (nu, nx) = (f.dims.nu, f.dims.nx);
    let stride = nu + nx + 1;
    let last = nu - rho + nx;
    // y_i = ((Td)_i − Σ_{l>i} U_il y_l) / U_ii with y = −m₀.
    for i in (0..rho).rev() {
        let mut v = d[i];
        for l in i + 1..rho {
            v += f.u11[i * rho + l] * f.m[l * stride + last];
        }
        f.m[i * stride + last] = -v / f.u11[i * rho + i];
    }
}

/// `Eᵀ (H̃ e₀ + g̃)` with `e₀` nonzero at the eliminated controls only.
fn reduced_gradient(f: &Factor, g: &[f64], out: &mut [f64], n: usize, nr: usize) {
    let (nu, nx, rho) = (f.dims.nu, f.dims.nx, f.rho);
    let nb = nu - rho;
    let stride = nu + nx + 1;
    let mut v = [0.0f64; 64];
    v[..n].copy_from_slice(&g[..n]);
    for a in 0..rho {
        let m0 = f.m[a * stride + nr];
        for (vi, h) in v.iter_mut().zip(&f.h_elim[a * n..(a + 1) * n]) {
            *vi += h * m0;
        }
    }
    // (Eᵀ v)_j = v[its variable] + Σ_a M[a][j] v[order[a]].
    for j in 0..nr {
        let own = if j < nb {
            f.order[rho + j]
        } else {
            nu + (j - nb)
        };
        let mut s = v[own];
        for a in 0..rho {
            s += f.m[a * stride + j] * v[f.order[a]];
        }
        out[j] = s;
    }
}

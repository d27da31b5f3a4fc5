//! The scalar types the model's formulas are evaluated with.
//!
//! [`Real`] is the small set of operations the formulas use. It holds for
//! every num-dual number (and `f64`), and for two plain forward-mode types of
//! our own that have no `Option` inside and vectorise well: [`Jet`] (value and
//! gradient) and [`Jet2`] (value, gradient and the packed lower triangle of the
//! Hessian). They carry the batch derivatives; num-dual's types serve as the
//! independent route in the tests.

// Product rules add inside `Mul` impls by nature.
#![allow(clippy::suspicious_arithmetic_impl)]

use num_dual::DualNum;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// The operations the model's formulas need.
pub(crate) trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The value (real part).
    fn re(&self) -> f64;
    /// `(sin x, cos x)`.
    fn sin_cos(&self) -> (Self, Self);
    /// `√x`.
    fn sqrt(&self) -> Self;
    /// `1/x`.
    fn recip(&self) -> Self;
}

impl<T: DualNum<f64> + Copy> Real for T {
    #[inline(always)]
    fn re(&self) -> f64 {
        DualNum::re(self)
    }
    #[inline(always)]
    fn sin_cos(&self) -> (Self, Self) {
        DualNum::sin_cos(self)
    }
    #[inline(always)]
    fn sqrt(&self) -> Self {
        DualNum::sqrt(self)
    }
    #[inline(always)]
    fn recip(&self) -> Self {
        DualNum::recip(self)
    }
}

/// Value and gradient with respect to `N` variables.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Jet<const N: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub d: [f64; N],
}

impl<const N: usize> Jet<N> {
    /// Independent variables at `x`.
    #[inline(always)]
    pub fn vars(x: [f64; N]) -> [Self; N] {
        std::array::from_fn(|i| {
            let mut d = [0.0; N];
            d[i] = 1.0;
            Jet { re: x[i], d }
        })
    }
    /// `f(self)` from `f`, `f'` at the value.
    #[inline(always)]
    fn chain(self, f0: f64, f1: f64) -> Self {
        Jet {
            re: f0,
            d: self.d.map(|v| v * f1),
        }
    }
}

impl<const N: usize> Add for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Jet {
            re: self.re + o.re,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
        }
    }
}
impl<const N: usize> Sub for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Jet {
            re: self.re - o.re,
            d: std::array::from_fn(|i| self.d[i] - o.d[i]),
        }
    }
}
impl<const N: usize> Mul for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        Jet {
            re: self.re * o.re,
            d: std::array::from_fn(|i| self.d[i] * o.re + o.d[i] * self.re),
        }
    }
}
impl<const N: usize> Div for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        let q = self.re * inv;
        Jet {
            re: q,
            d: std::array::from_fn(|i| (self.d[i] - o.d[i] * q) * inv),
        }
    }
}
impl<const N: usize> Neg for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Jet {
            re: -self.re,
            d: self.d.map(|v| -v),
        }
    }
}
impl<const N: usize> Add<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Jet {
            re: self.re + o,
            d: self.d,
        }
    }
}
impl<const N: usize> Sub<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Jet {
            re: self.re - o,
            d: self.d,
        }
    }
}
impl<const N: usize> Mul<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        Jet {
            re: self.re * o,
            d: self.d.map(|v| v * o),
        }
    }
}
impl<const N: usize> Div<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self * (1.0 / o)
    }
}
impl<const N: usize> Real for Jet<N> {
    #[inline(always)]
    fn re(&self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn sin_cos(&self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c), self.chain(c, -s))
    }
    #[inline(always)]
    fn sqrt(&self) -> Self {
        let r = self.re.sqrt();
        self.chain(r, 0.5 / r)
    }
    #[inline(always)]
    fn recip(&self) -> Self {
        let inv = 1.0 / self.re;
        self.chain(inv, -inv * inv)
    }
}

/// Value, gradient and Hessian with respect to `N` variables; the Hessian's
/// lower triangle is packed row by row into `M = N(N+1)/2` entries
/// (`(a, b)`, `a ≥ b`, at `a(a+1)/2 + b`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Jet2<const N: usize, const M: usize> {
    /// Value.
    pub re: f64,
    /// Gradient.
    pub d: [f64; N],
    /// Packed lower triangle of the Hessian.
    pub h: [f64; M],
}

impl<const N: usize, const M: usize> Jet2<N, M> {
    /// Independent variables at `x`.
    #[inline(always)]
    pub fn vars(x: [f64; N]) -> [Self; N] {
        debug_assert_eq!(M, N * (N + 1) / 2);
        std::array::from_fn(|i| {
            let mut d = [0.0; N];
            d[i] = 1.0;
            Jet2 {
                re: x[i],
                d,
                h: [0.0; M],
            }
        })
    }
    /// `f(self)` from `f`, `f'`, `f''` at the value.
    #[inline(always)]
    fn chain(self, f0: f64, f1: f64, f2: f64) -> Self {
        let mut h = [0.0; M];
        let mut n = 0;
        for a in 0..N {
            for b in 0..=a {
                h[n] = f1 * self.h[n] + f2 * self.d[a] * self.d[b];
                n += 1;
            }
        }
        Jet2 {
            re: f0,
            d: self.d.map(|v| v * f1),
            h,
        }
    }
}

impl<const N: usize, const M: usize> Add for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Jet2 {
            re: self.re + o.re,
            d: std::array::from_fn(|i| self.d[i] + o.d[i]),
            h: std::array::from_fn(|i| self.h[i] + o.h[i]),
        }
    }
}
impl<const N: usize, const M: usize> Sub for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Jet2 {
            re: self.re - o.re,
            d: std::array::from_fn(|i| self.d[i] - o.d[i]),
            h: std::array::from_fn(|i| self.h[i] - o.h[i]),
        }
    }
}
impl<const N: usize, const M: usize> Mul for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut h = [0.0; M];
        let mut n = 0;
        for a in 0..N {
            for b in 0..=a {
                h[n] =
                    self.re * o.h[n] + o.re * self.h[n] + self.d[a] * o.d[b] + self.d[b] * o.d[a];
                n += 1;
            }
        }
        Jet2 {
            re: self.re * o.re,
            d: std::array::from_fn(|i| self.d[i] * o.re + o.d[i] * self.re),
            h,
        }
    }
}
impl<const N: usize, const M: usize> Div for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.re;
        self * o.chain(inv, -inv * inv, 2.0 * inv * inv * inv)
    }
}
impl<const N: usize, const M: usize> Neg for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Jet2 {
            re: -self.re,
            d: self.d.map(|v| -v),
            h: self.h.map(|v| -v),
        }
    }
}
impl<const N: usize, const M: usize> Add<f64> for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: f64) -> Self {
        Jet2 {
            re: self.re + o,
            ..self
        }
    }
}
impl<const N: usize, const M: usize> Sub<f64> for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: f64) -> Self {
        Jet2 {
            re: self.re - o,
            ..self
        }
    }
}
impl<const N: usize, const M: usize> Mul<f64> for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: f64) -> Self {
        Jet2 {
            re: self.re * o,
            d: self.d.map(|v| v * o),
            h: self.h.map(|v| v * o),
        }
    }
}
impl<const N: usize, const M: usize> Div<f64> for Jet2<N, M> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: f64) -> Self {
        self * (1.0 / o)
    }
}
impl<const N: usize, const M: usize> Real for Jet2<N, M> {
    #[inline(always)]
    fn re(&self) -> f64 {
        self.re
    }
    #[inline(always)]
    fn sin_cos(&self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (self.chain(s, c, -s), self.chain(c, -s, -c))
    }
    #[inline(always)]
    fn sqrt(&self) -> Self {
        let r = self.re.sqrt();
        self.chain(r, 0.5 / r, -0.25 / (r * self.re))
    }
    #[inline(always)]
    fn recip(&self) -> Self {
        let inv = 1.0 / self.re;
        self.chain(inv, -inv * inv, 2.0 * inv * inv * inv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Dual2SVec64, DualSVec64};

    /// A formula exercising every operation.
    fn f<T: Real>(x: [T; 3]) -> T {
        let (s, c) = (x[0] * x[1]).sin_cos();
        (s * x[2] + c / x[1] - x[0] * 2.5 + 3.0 + x[1].recip()).sqrt() / (x[2] + 3.0)
            - (-x[1]).sin_cos().0 * 0.5
            + x[0] / 4.0
            - 0.1
    }

    #[test]
    fn jets_agree_with_num_dual() {
        let x = [0.3, -1.2, 0.7];
        let j = f(Jet::vars(x));
        let j2 = f(Jet2::<3, 6>::vars(x));
        let d = f(crate::ad::seed::<3>(x));
        let d2 = f(crate::ad::seed2::<3>(x));
        let g = crate::ad::grad(&d);
        let hm = crate::ad::hess(&d2);
        let _: (DualSVec64<3>, Dual2SVec64<3>) = (d, d2);
        assert!((j.re - d.re).abs() < 1e-15 && (j2.re - d.re).abs() < 1e-15);
        for i in 0..3 {
            assert!((j.d[i] - g[i]).abs() < 1e-14, "{i}");
            assert!((j2.d[i] - g[i]).abs() < 1e-14, "{i}");
        }
        let mut n = 0;
        for a in 0..3 {
            for b in 0..=a {
                assert!((j2.h[n] - hm[(a, b)]).abs() < 1e-13, "({a},{b})");
                n += 1;
            }
        }
    }
}

//! Seeding and reading num-dual numbers of fixed size.

use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::{Derivative, Dual2SVec64, DualSVec64};

/// First-order duals for `N` independent variables at `x`.
#[inline(always)]
pub(crate) fn seed<const N: usize>(x: [f64; N]) -> [DualSVec64<N>; N] {
    std::array::from_fn(|i| {
        DualSVec64::new(x[i], Derivative::derivative_generic(Const::<N>, U1, i))
    })
}

/// The gradient part of a first-order dual.
#[inline(always)]
pub(crate) fn grad<const N: usize>(d: &DualSVec64<N>) -> SVector<f64, N> {
    d.eps.unwrap_generic(Const::<N>, U1)
}

/// Second-order duals for `N` independent variables at `x`.
#[inline(always)]
pub(crate) fn seed2<const N: usize>(x: [f64; N]) -> [Dual2SVec64<N>; N] {
    std::array::from_fn(|i| {
        Dual2SVec64::new(
            x[i],
            Derivative::derivative_generic(U1, Const::<N>, i),
            Derivative::none(),
        )
    })
}

/// The Hessian part of a second-order dual.
#[inline(always)]
pub(crate) fn hess<const N: usize>(d: &Dual2SVec64<N>) -> SMatrix<f64, N, N> {
    d.v2.unwrap_generic(Const::<N>, Const::<N>)
}

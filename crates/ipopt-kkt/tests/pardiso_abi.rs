//! The Pardiso entry points as IPOPT calls them (1-based upper CSR, phases
//! 11/22/33/−1), including the faults: each returns Pardiso's error code and
//! nothing panics or unwinds.

use ipopt_kkt::pardiso::{self, error, iparm};
use std::os::raw::{c_int, c_void};
use std::ptr;

/// One Pardiso "instance": the handle array and parameters, as IPOPT keeps them.
struct Instance {
    pt: [*mut c_void; 64],
    iparm: [c_int; 64],
    dparm: [f64; 64],
}

impl Instance {
    fn new() -> Self {
        let mut me = Instance {
            // IPOPT passes uninitialised memory; pardisoinit must clear it.
            pt: [std::ptr::dangling_mut::<c_void>(); 64],
            iparm: [7; 64],
            dparm: [7.0; 64],
        };
        let (mtype, solver, mut err) = (-2, 0, 99);
        // SAFETY: arrays of 64 entries, as the contract asks.
        unsafe {
            pardiso::pardisoinit(
                me.pt.as_mut_ptr().cast(),
                &mtype,
                &solver,
                me.iparm.as_mut_ptr(),
                me.dparm.as_mut_ptr(),
                &mut err,
            )
        };
        assert_eq!(err, error::NONE);
        assert!(me.pt.iter().all(|p| p.is_null()), "pardisoinit clears pt");
        assert_eq!(me.iparm[iparm::OVERWRITE_RHS], 1);
        me
    }

    /// One `pardiso` call with matrix type −2; returns the error code.
    fn call(&mut self, phase: c_int, n: c_int, m: &Csr, b: &mut [f64], nrhs: c_int) -> c_int {
        self.call_typed(-2, phase, n, m, b, nrhs)
    }

    fn call_typed(
        &mut self,
        mtype: c_int,
        phase: c_int,
        n: c_int,
        m: &Csr,
        b: &mut [f64],
        nrhs: c_int,
    ) -> c_int {
        let (maxfct, mnum, msglvl) = (1, 1, 0);
        let mut x = vec![0.0; b.len()];
        let mut err = 99;
        // SAFETY: sizes as the contract asks (the tests that break them break
        // only what the solver checks before reading).
        unsafe {
            pardiso::pardiso(
                self.pt.as_mut_ptr(),
                &maxfct,
                &mnum,
                &mtype,
                &phase,
                &n,
                m.a.as_ptr(),
                m.ia.as_ptr(),
                m.ja.as_ptr(),
                ptr::null(),
                &nrhs,
                self.iparm.as_mut_ptr(),
                &msglvl,
                b.as_mut_ptr(),
                x.as_mut_ptr(),
                &mut err,
                self.dparm.as_mut_ptr(),
            )
        };
        err
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        let m = Csr::empty();
        assert_eq!(self.call(-1, 0, &m, &mut [], 0), error::NONE);
        assert!(self.pt[0].is_null(), "phase -1 frees the handle");
    }
}

/// A 1-based upper CSR matrix.
struct Csr {
    ia: Vec<c_int>,
    ja: Vec<c_int>,
    a: Vec<f64>,
}

impl Csr {
    fn empty() -> Self {
        Csr {
            ia: vec![1],
            ja: vec![],
            a: vec![],
        }
    }

    /// [[4, 1, 0], [1, 0, 2], [0, 2, -1]] (a small KKT-like matrix): upper rows.
    fn small() -> Self {
        Csr {
            ia: vec![1, 3, 5, 6],
            ja: vec![1, 2, 2, 3, 3],
            a: vec![4.0, 1.0, 0.0, 2.0, -1.0],
        }
    }
}

fn small_times(x: [f64; 3]) -> [f64; 3] {
    [4.0 * x[0] + x[1], x[0] + 2.0 * x[2], 2.0 * x[1] - x[2]]
}

#[test]
fn phases_11_22_33_solve_and_report_the_inertia() {
    let mut inst = Instance::new();
    let m = Csr::small();
    assert_eq!(inst.call(11, 3, &m, &mut [], 0), error::NONE);
    assert_eq!(inst.call(22, 3, &m, &mut [], 0), error::NONE);
    // Eigenvalues of [[4,1,0],[1,0,2],[0,2,-1]]: two positive... count by the determinant signs.
    let (pos, neg) = (
        inst.iparm[iparm::POSITIVE_EIGENVALUES],
        inst.iparm[iparm::NEGATIVE_EIGENVALUES],
    );
    assert_eq!(pos + neg, 3);
    // Leading minors 4, -1, det = 4(0·-1 - 4) - 1(-1 - 0) = -15: signs +, -, + => 2 positive, 1 negative.
    assert_eq!((pos, neg), (2, 1));
    assert_eq!(inst.iparm[iparm::PERTURBED_PIVOTS], 0);
    // Two right-hand sides at once, overwritten by the solutions.
    let (x1, x2) = ([1.0, 2.0, 3.0], [-1.0, 0.5, 0.25]);
    let mut b: Vec<f64> = small_times(x1).into_iter().chain(small_times(x2)).collect();
    assert_eq!(inst.call(33, 3, &m, &mut b, 2), error::NONE);
    for (got, want) in b.iter().zip(x1.iter().chain(&x2)) {
        assert!((got - want).abs() < 1e-13, "{b:?}");
    }
    // A combined phase re-factorises and solves.
    let mut b = small_times(x1).to_vec();
    assert_eq!(inst.call(23, 3, &m, &mut b, 1), error::NONE);
    assert!((b[2] - 3.0).abs() < 1e-13);
    let stats = pardiso::thread_statistics();
    assert!(
        stats.analyses >= 1 && stats.factorizations >= 2 && stats.solves >= 2,
        "{stats:?}"
    );
}

#[test]
fn a_singular_matrix_is_error_minus_4_with_the_counts_filled() {
    let mut inst = Instance::new();
    // [[1, 1], [1, 1]]: eigenvalues 2 and 0.
    let m = Csr {
        ia: vec![1, 3, 4],
        ja: vec![1, 2, 2],
        a: vec![1.0, 1.0, 1.0],
    };
    assert_eq!(inst.call(11, 2, &m, &mut [], 0), error::NONE);
    assert_eq!(inst.call(22, 2, &m, &mut [], 0), error::ZERO_PIVOT);
    assert_eq!(inst.iparm[iparm::POSITIVE_EIGENVALUES], 1);
    assert_eq!(inst.iparm[iparm::NEGATIVE_EIGENVALUES], 0);
}

#[test]
fn faults_return_input_errors_without_panicking() {
    let mut inst = Instance::new();
    let good = Csr::small();
    // A solve or factorisation before any analysis.
    assert_eq!(inst.call(33, 3, &good, &mut [0.0; 3], 1), error::INPUT);
    assert_eq!(inst.call(22, 3, &good, &mut [], 0), error::INPUT);
    // Unknown phase, matrix type, negative order.
    assert_eq!(inst.call(44, 3, &good, &mut [], 0), error::INPUT);
    assert_eq!(inst.call_typed(11, 11, 3, &good, &mut [], 0), error::INPUT);
    assert_eq!(inst.call(11, -3, &good, &mut [], 0), error::INPUT);
    // Malformed patterns: not 1-based, decreasing, below the diagonal, unsorted.
    let mut bad = Csr::small();
    bad.ia[0] = 0;
    assert_eq!(inst.call(11, 3, &bad, &mut [], 0), error::INPUT);
    let mut bad = Csr::small();
    bad.ia[2] = 2;
    assert_eq!(inst.call(11, 3, &bad, &mut [], 0), error::INPUT);
    let mut bad = Csr::small();
    bad.ja[2] = 1; // row 2 holding column 1: the lower triangle
    assert_eq!(inst.call(11, 3, &bad, &mut [], 0), error::INPUT);
    let mut bad = Csr::small();
    bad.ja.swap(0, 1);
    assert_eq!(inst.call(11, 3, &bad, &mut [], 0), error::INPUT);
    // NaN entries, at analysis and at factorisation.
    let mut nan = Csr::small();
    nan.a[3] = f64::NAN;
    assert_eq!(inst.call(11, 3, &nan, &mut [], 0), error::INPUT);
    assert_eq!(inst.call(11, 3, &good, &mut [], 0), error::NONE);
    assert_eq!(inst.call(22, 3, &nan, &mut [], 0), error::INPUT);
    // A different order than analysed.
    assert_eq!(inst.call(22, 2, &good, &mut [], 0), error::INPUT);
    // After the faults the instance still works.
    assert_eq!(inst.call(22, 3, &good, &mut [], 0), error::NONE);
    let mut b = small_times([1.0, 1.0, 1.0]).to_vec();
    assert_eq!(inst.call(33, 3, &good, &mut b, 1), error::NONE);
    assert!((b[0] - 1.0).abs() < 1e-13);
    // Non-finite right-hand side.
    let mut b = vec![f64::INFINITY, 0.0, 0.0];
    assert_eq!(inst.call(33, 3, &good, &mut b, 1), error::INPUT);
}

#[test]
fn null_pointers_are_input_errors() {
    /// An analysis call with no matrix arrays, the given handle and iparm.
    fn analysis_without_matrix(pt: *mut *mut c_void, iparm: *mut c_int) -> c_int {
        let (mtype, phase, n, one) = (-2, 11, 3, 1);
        let mut err = 99;
        // SAFETY: null where the solver must check before reading.
        unsafe {
            pardiso::pardiso(
                pt,
                &one,
                &one,
                &mtype,
                &phase,
                &n,
                ptr::null(),
                ptr::null(),
                ptr::null(),
                ptr::null(),
                &one,
                iparm,
                ptr::null(),
                ptr::null_mut(),
                ptr::null_mut(),
                &mut err,
                ptr::null_mut(),
            )
        };
        err
    }
    assert_eq!(
        analysis_without_matrix(ptr::null_mut(), ptr::null_mut()),
        error::INPUT,
        "no handle, no iparm"
    );
    let mut inst = Instance::new();
    let mut iparm = inst.iparm;
    assert_eq!(
        analysis_without_matrix(inst.pt.as_mut_ptr(), iparm.as_mut_ptr()),
        error::INPUT,
        "a handle but no ia/ja/a"
    );
    inst.iparm = iparm;
}

#[test]
fn the_installed_shim_answers_through_its_handle_and_to_no_other_name() {
    ipopt_kkt::install().expect("the shim loads");
    assert!(ipopt_kkt::is_installed());
    let handle = ipopt_kkt::open_shim().expect("a handle to the loaded shim");
    // SAFETY: lookups of a loaded library's symbols only.
    unsafe {
        // Not under Pardiso's name: only under its own, unique one.
        assert!(
            dlopen(c"libpardiso.so".as_ptr(), RTLD_NOW | RTLD_NOLOAD).is_null(),
            "libpardiso.so resolves to a loaded object"
        );
        assert_eq!(
            dlopen(ipopt_kkt::SHIM_SONAME.as_ptr(), RTLD_NOW | RTLD_NOLOAD),
            handle
        );
        // Its symbols joined no global scope.
        assert!(dlsym(std::ptr::null_mut(), c"kkt_shim_register".as_ptr()).is_null());
        for symbol in [c"pardisoinit", c"pardiso", c"pardiso_ipopt_newinterface"] {
            assert!(
                !dlsym(handle, symbol.as_ptr()).is_null(),
                "{symbol:?} exported"
            );
        }
        // Call pardisoinit through the shim: it must reach this crate.
        let init: unsafe extern "C" fn(
            *mut c_void,
            *const c_int,
            *const c_int,
            *mut c_int,
            *mut f64,
            *mut c_int,
        ) = std::mem::transmute(dlsym(handle, c"pardisoinit".as_ptr()));
        let mut pt = [std::ptr::dangling_mut::<c_void>(); 64];
        let mut iparm = [5; 64];
        let (mtype, solver, mut err) = (-2, 0, 99);
        init(
            pt.as_mut_ptr().cast(),
            &mtype,
            &solver,
            iparm.as_mut_ptr(),
            ptr::null_mut(),
            &mut err,
        );
        assert_eq!(err, 0);
        assert!(pt.iter().all(|p| p.is_null()));
        assert_eq!(iparm[iparm::OVERWRITE_RHS], 1);
    }
    assert_eq!(ipopt_kkt::install(), Ok(()), "installing twice is harmless");
    assert_eq!(ipopt_kkt::open_shim(), Ok(handle), "the same object again");
}

extern "C" {
    fn dlopen(filename: *const std::os::raw::c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const std::os::raw::c_char) -> *mut c_void;
}

const RTLD_NOW: c_int = 2;
const RTLD_NOLOAD: c_int = 4;

/// A banded matrix of order `n` (tridiagonal, indefinite diagonal): big
/// enough that its analysis takes a while at large `n`.
fn banded(n: usize) -> Csr {
    let (mut ia, mut ja, mut a) = (vec![1], Vec::new(), Vec::new());
    for i in 0..n {
        ja.push(i as c_int + 1);
        a.push(if i % 2 == 0 { 4.0 } else { -4.0 });
        if i + 1 < n {
            ja.push(i as c_int + 2);
            a.push(1.0);
        }
        ia.push(ja.len() as c_int + 1);
    }
    Csr { ia, ja, a }
}

/// The analysis polls no predicate itself (faer's ordering cannot): when a
/// stop is requested while it runs, it is abandoned on its worker thread and
/// the call returns with the internal-error code, which makes IPOPT end the
/// solve (a completed analysis would return success: the matrix is fine);
/// the instance stays usable for a new analysis.
#[test]
fn a_stop_requested_during_the_analysis_abandons_it() {
    let mut inst = Instance::new();
    let n = 400_000; // about 0.2 s of analysis, against the 10 ms polls
    let m = banded(n);
    let polls = std::cell::Cell::new(0);
    let stop_after_the_first_poll = || {
        polls.set(polls.get() + 1);
        polls.get() > 1
    };
    let code = ipopt_kkt::interruptible(&stop_after_the_first_poll, || {
        inst.call(11, n as c_int, &m, &mut [], 0)
    });
    assert_eq!(code, error::INTERNAL, "after {} polls", polls.get());
    assert_eq!(inst.call(11, n as c_int, &m, &mut [], 0), error::NONE);
    assert_eq!(inst.call(22, n as c_int, &m, &mut [], 0), error::NONE);
    assert_eq!(
        inst.iparm[iparm::POSITIVE_EIGENVALUES] + inst.iparm[iparm::NEGATIVE_EIGENVALUES],
        n as c_int
    );
}

#[test]
fn in_a_reusing_scope_a_later_solver_takes_the_released_one_s_storage_not_its_factor() {
    // `banded(60)`'s values scaled: another matrix of the same pattern.
    let first = banded(60);
    let mut second = banded(60);
    for (k, v) in second.a.iter_mut().enumerate() {
        *v *= 1.0 + 0.01 * (k % 7) as f64;
    }
    // Independent reference: the second matrix solved by a solver outside any scope.
    let b0: Vec<f64> = (0..60).map(|i| (i as f64 * 0.3).sin()).collect();
    let mut want = b0.clone();
    {
        let mut fresh = Instance::new();
        assert_eq!(fresh.call(11, 60, &second, &mut [], 0), error::NONE);
        assert_eq!(fresh.call(22, 60, &second, &mut [], 0), error::NONE);
        assert_eq!(fresh.call(33, 60, &second, &mut want, 1), error::NONE);
    }
    pardiso::reset_thread_statistics();
    ipopt_kkt::reusing_analyses(|| {
        {
            // One solve, as an IPOPT solve of a receding-horizon step does,
            // then phase −1 (the drop).
            let mut a = Instance::new();
            let mut b = b0.clone();
            assert_eq!(a.call(11, 60, &first, &mut [], 0), error::NONE);
            assert_eq!(a.call(22, 60, &first, &mut [], 0), error::NONE);
            assert_eq!(a.call(33, 60, &first, &mut b, 1), error::NONE);
        }
        let mut b = Instance::new();
        assert_eq!(b.call(11, 60, &second, &mut [], 0), error::NONE);
        // The released solver's factor is not there to solve with.
        let mut x = b0.clone();
        assert_ne!(b.call(33, 60, &second, &mut x, 1), error::NONE);
        assert_eq!(b.call(22, 60, &second, &mut [], 0), error::NONE);
        let mut x = b0.clone();
        assert_eq!(b.call(33, 60, &second, &mut x, 1), error::NONE);
        for (i, (p, q)) in x.iter().zip(&want).enumerate() {
            assert!(
                (p - q).abs() <= 1e-12 * (1.0 + q.abs()),
                "x[{i}]: {p} vs {q}"
            );
        }
    });
    assert_eq!(
        pardiso::thread_statistics().analyses,
        1,
        "one analysis for both"
    );
}

#[test]
fn in_a_reusing_scope_a_pattern_of_the_same_size_but_other_entries_is_analysed_anew() {
    // `banded(40)` and the same matrix with row 37's off-diagonal entry in
    // column 39 instead of 38 (1-based): the same row starts `ia`, other
    // columns `ja`. The kept analysis must not be taken for it, and both
    // solve as a solver outside the scope does.
    let first = banded(40);
    let mut moved = banded(40);
    let j = moved.ia[36] as usize - 1; // row 37: (37, 37), (37, 38)
    assert_eq!(moved.ja[j + 1], 38);
    moved.ja[j + 1] = 39;
    assert_eq!(moved.ia, first.ia);
    let b0: Vec<f64> = (0..40).map(|i| (i as f64 * 0.7).cos()).collect();
    let solve = |inst: &mut Instance, m: &Csr| {
        let mut x = b0.clone();
        assert_eq!(inst.call(11, 40, m, &mut [], 0), error::NONE);
        assert_eq!(inst.call(22, 40, m, &mut [], 0), error::NONE);
        assert_eq!(inst.call(33, 40, m, &mut x, 1), error::NONE);
        x
    };
    let want: Vec<Vec<f64>> = [&first, &moved]
        .iter()
        .map(|m| solve(&mut Instance::new(), m))
        .collect();
    pardiso::reset_thread_statistics();
    let got: Vec<Vec<f64>> = ipopt_kkt::reusing_analyses(|| {
        [&first, &moved, &first, &moved]
            .iter()
            .map(|m| solve(&mut Instance::new(), m))
            .collect()
    });
    assert_eq!(pardiso::thread_statistics().analyses, 2, "one per pattern");
    for (i, x) in got.iter().enumerate() {
        assert_eq!(x, &want[i % 2], "solve {i}");
    }
    assert_ne!(want[0], want[1], "the two matrices differ");
}

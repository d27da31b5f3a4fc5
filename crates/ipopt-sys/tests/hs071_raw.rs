//! IPOPT's HS071 example through the raw C interface.
//!
//! min x1 x4 (x1 + x2 + x3) + x3  s.t.  x1 x2 x3 x4 >= 25,  sum xi^2 = 40,  1 <= x <= 5,
//! from x0 = (1, 5, 5, 1). Reference values are the ones IPOPT's documentation
//! prints for this example; the KKT conditions are checked independently.

// Index loops mirror the maths of the example.
#![allow(clippy::needless_range_loop)]

use ipopt::{BasicProblem, ConstrainedProblem, Hs071};
use ipopt_sys::*;
use std::ffi::CString;
use std::os::raw::c_char;
use std::slice;

/// These tests solve with IPOPT's default linear solver, Debian's MUMPS,
/// which is not thread-safe: two solves at once in this process hung.
static MUMPS: std::sync::Mutex<()> = std::sync::Mutex::new(());

// HS071's maths is written once, in the safe crate's `ipopt::Hs071`; these
// callbacks only move it through the raw C interface.
const X_STAR: [f64; 4] = ipopt::Hs071::X_STAR;
const F_STAR: f64 = ipopt::Hs071::F_STAR;
/// IPOPT's sign convention: grad f + J^T lambda - z_L + z_U = 0.
const LAMBDA_STAR: [f64; 2] = ipopt::Hs071::LAMBDA_STAR;
const Z_L0_STAR: f64 = 1.087_871;

/// IPOPT's `Bool` of a callback's answer.
fn ok(answer: bool) -> Bool {
    Bool::from(answer)
}

unsafe extern "C" fn eval_f(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    obj: *mut Number,
    _u: UserDataPtr,
) -> Bool {
    ok(Hs071.objective(slice::from_raw_parts(x, 4), new_x != 0, &mut *obj))
}

unsafe extern "C" fn eval_grad_f(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    grad: *mut Number,
    _u: UserDataPtr,
) -> Bool {
    let g = slice::from_raw_parts_mut(grad, 4);
    ok(Hs071.objective_grad(slice::from_raw_parts(x, 4), new_x != 0, g))
}

unsafe extern "C" fn eval_g(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    _m: Index,
    g: *mut Number,
    _u: UserDataPtr,
) -> Bool {
    let g = slice::from_raw_parts_mut(g, 2);
    ok(Hs071.constraint(slice::from_raw_parts(x, 4), new_x != 0, g))
}

unsafe extern "C" fn eval_jac_g(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    _m: Index,
    nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    _u: UserDataPtr,
) -> Bool {
    let nele = nele as usize;
    if values.is_null() {
        let (r, c) = (
            slice::from_raw_parts_mut(i_row, nele),
            slice::from_raw_parts_mut(j_col, nele),
        );
        ok(Hs071.constraint_jacobian_indices(r, c))
    } else {
        let v = slice::from_raw_parts_mut(values, nele);
        ok(Hs071.constraint_jacobian_values(slice::from_raw_parts(x, 4), new_x != 0, v))
    }
}

unsafe extern "C" fn eval_h(
    _n: Index,
    x: *mut Number,
    new_x: Bool,
    obj_factor: Number,
    _m: Index,
    lambda: *mut Number,
    _new_lambda: Bool,
    nele: Index,
    i_row: *mut Index,
    j_col: *mut Index,
    values: *mut Number,
    _u: UserDataPtr,
) -> Bool {
    let nele = nele as usize;
    if values.is_null() {
        let (r, c) = (
            slice::from_raw_parts_mut(i_row, nele),
            slice::from_raw_parts_mut(j_col, nele),
        );
        ok(Hs071.hessian_indices(r, c))
    } else {
        let (x, l) = (
            slice::from_raw_parts(x, 4),
            slice::from_raw_parts(lambda, 2),
        );
        let v = slice::from_raw_parts_mut(values, nele);
        ok(Hs071.hessian_values(x, new_x != 0, obj_factor, l, v))
    }
}

fn cstr(s: &str) -> CString {
    CString::new(s).expect("no NUL in option names")
}

/// The solution IPOPT returned is HS071's: objective, point, constraint
/// values, multipliers, and the Lagrangian's stationarity from the analytic
/// gradient and Jacobian.
fn assert_hs071_optimum(
    obj: f64,
    x: &[f64; 4],
    g: &[f64; 2],
    lambda: &[f64; 2],
    z_l: &[f64; 4],
    z_u: &[f64; 4],
) {
    assert!((obj - F_STAR).abs() < 1e-6, "objective {obj}");
    for i in 0..4 {
        assert!((x[i] - X_STAR[i]).abs() < 1e-6, "x[{i}] = {}", x[i]);
    }
    // IPOPT relaxes bounds by 1e-8 relative (bound_relax_factor).
    assert!(
        (g[0] - 25.0).abs() < 1e-6 && (g[1] - 40.0).abs() < 1e-6,
        "g = {g:?}"
    );
    for i in 0..2 {
        assert!(
            (lambda[i] - LAMBDA_STAR[i]).abs() < 1e-6,
            "lambda[{i}] = {}",
            lambda[i]
        );
    }
    assert!((z_l[0] - Z_L0_STAR).abs() < 1e-5, "z_L[0] = {}", z_l[0]);
    // Bounds inactive at the optimum: their multipliers vanish.
    for i in 1..4 {
        assert!(z_l[i].abs() < 1e-6, "z_L[{i}] = {}", z_l[i]);
    }
    for (i, z) in z_u.iter().enumerate() {
        assert!(z.abs() < 1e-6, "z_U[{i}] = {z}");
    }

    // Stationarity of the Lagrangian, from the analytic gradient and Jacobian.
    let (mut grad, mut jac) = ([0.0; 4], [0.0; 8]);
    assert!(Hs071.objective_grad(x, true, &mut grad));
    assert!(Hs071.constraint_jacobian_values(x, true, &mut jac));
    for i in 0..4 {
        let r = grad[i] + jac[i] * lambda[0] + jac[4 + i] * lambda[1] - z_l[i] + z_u[i];
        assert!(r.abs() < 1e-7, "stationarity residual {i}: {r}");
    }
}
#[test]
fn hs071_through_the_raw_c_interface() {
    let _one_at_a_time = MUMPS.lock().unwrap_or_else(|e| e.into_inner());
    let mut x_l = [1.0; 4];
    let mut x_u = [5.0; 4];
    let mut g_l = [25.0, 40.0];
    let mut g_u = [2.0e19, 40.0];
    let mut x = [1.0, 5.0, 5.0, 1.0];
    let mut g = [0.0; 2];
    let mut obj = 0.0;
    let mut lambda = [0.0; 2];
    let mut z_l = [0.0; 4];
    let mut z_u = [0.0; 4];

    let status = unsafe {
        let problem = CreateIpoptProblem(
            4,
            x_l.as_mut_ptr(),
            x_u.as_mut_ptr(),
            2,
            g_l.as_mut_ptr(),
            g_u.as_mut_ptr(),
            8,
            10,
            0,
            Some(eval_f),
            Some(eval_g),
            Some(eval_grad_f),
            Some(eval_jac_g),
            Some(eval_h),
        );
        assert!(!problem.is_null(), "CreateIpoptProblem returned NULL");
        let (sb, yes) = (cstr("sb"), cstr("yes"));
        assert_eq!(
            AddIpoptStrOption(
                problem,
                sb.as_ptr() as *mut c_char,
                yes.as_ptr() as *mut c_char
            ),
            1
        );
        let pl = cstr("print_level");
        assert_eq!(AddIpoptIntOption(problem, pl.as_ptr() as *mut c_char, 0), 1);
        let tol = cstr("tol");
        assert_eq!(
            AddIpoptNumOption(problem, tol.as_ptr() as *mut c_char, 1e-9),
            1
        );
        let status = IpoptSolve(
            problem,
            x.as_mut_ptr(),
            g.as_mut_ptr(),
            &mut obj,
            lambda.as_mut_ptr(),
            z_l.as_mut_ptr(),
            z_u.as_mut_ptr(),
            std::ptr::null_mut(),
        );
        FreeIpoptProblem(problem);
        status
    };

    assert_eq!(status, Solve_Succeeded);
    assert_hs071_optimum(obj, &x, &g, &lambda, &z_l, &z_u);
}

#[test]
fn hs071_through_the_session_shim_twice_and_a_bad_problem_refused() {
    let _one_at_a_time = MUMPS.lock().unwrap_or_else(|e| e.into_inner());
    let (x_l, x_u) = ([1.0; 4], [5.0; 4]);
    let (g_l, g_u) = ([25.0, 40.0], [2.0e19, 40.0]);
    let problem = IpoptSessionProblem {
        n: 4,
        m: 2,
        x_l: x_l.as_ptr(),
        x_u: x_u.as_ptr(),
        g_l: g_l.as_ptr(),
        g_u: g_u.as_ptr(),
        nele_jac: 8,
        nele_hess: 10,
        eval_f: Some(eval_f),
        eval_g: Some(eval_g),
        eval_grad_f: Some(eval_grad_f),
        eval_jac_g: Some(eval_jac_g),
        eval_h: Some(eval_h),
        intermediate: None,
    };
    unsafe {
        let session = CreateIpoptSession();
        assert!(!session.is_null(), "CreateIpoptSession returned NULL");
        for same_structure in [0, 1] {
            ClearIpoptSessionOptions(session);
            let (sb, yes, pl, tol) = (cstr("sb"), cstr("yes"), cstr("print_level"), cstr("tol"));
            assert_eq!(
                AddIpoptSessionStrOption(session, sb.as_ptr(), yes.as_ptr()),
                1
            );
            assert_eq!(AddIpoptSessionIntOption(session, pl.as_ptr(), 0), 1);
            assert_eq!(AddIpoptSessionNumOption(session, tol.as_ptr(), 1e-9), 1);
            let bad = cstr("no_such_option");
            assert_eq!(
                AddIpoptSessionNumOption(session, bad.as_ptr(), 1.0),
                IPOPT_SESSION_OPTION_UNKNOWN
            );
            // Each refusal has its code, decided before IPOPT could print.
            assert_eq!(
                AddIpoptSessionStrOption(session, tol.as_ptr(), yes.as_ptr()),
                IPOPT_SESSION_OPTION_WRONG_TYPE
            );
            assert_eq!(
                AddIpoptSessionIntOption(session, pl.as_ptr(), 13),
                IPOPT_SESSION_OPTION_INVALID_VALUE
            );
            let mut x = [1.0, 5.0, 5.0, 1.0];
            let (mut g, mut obj) = ([0.0; 2], 0.0);
            let (mut lambda, mut z_l, mut z_u) = ([0.0; 2], [0.0; 4], [0.0; 4]);
            let status = IpoptSessionSolve(
                session,
                &problem,
                same_structure,
                x.as_mut_ptr(),
                g.as_mut_ptr(),
                &mut obj,
                lambda.as_mut_ptr(),
                z_l.as_mut_ptr(),
                z_u.as_mut_ptr(),
                std::ptr::null_mut(),
            );
            assert_eq!(
                status, Solve_Succeeded,
                "solve with same_structure {same_structure}"
            );
            assert_hs071_optimum(obj, &x, &g, &lambda, &z_l, &z_u);
        }
        // No starting point: refused, not a crash.
        let (mut g, mut obj) = ([0.0; 2], 0.0);
        let status = IpoptSessionSolve(
            session,
            &problem,
            0,
            std::ptr::null_mut(),
            g.as_mut_ptr(),
            &mut obj,
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
        );
        assert_eq!(status, Invalid_Problem_Definition);
        FreeIpoptSession(session);
    }
}

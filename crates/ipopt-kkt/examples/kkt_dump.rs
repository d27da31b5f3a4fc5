//! Factorises a KKT matrix that IPOPT dumped (run IPOPT with the environment
//! variable `IPOPT_WRITE_MAT=1` and the built-in solver: it writes
//! `mat-ipopt_ITER-COUNT.iajaa`, 1-based upper CSR plus the right-hand side)
//! and prints the inertia, the timing and the residual; with `--dense` also
//! the inertia from a dense eigenvalue decomposition (nalgebra) to compare.
//!
//! With `--analyse FIRST` the analysis (ordering, matching, supernodes) is
//! done on the matrix in `FIRST` and `FILE` is factorised with it, as IPOPT
//! does (it analyses its first matrix only): the matching depends on the
//! values it sees, e.g. on the slacks' diagonals.
//!
//! `cargo run --release -p ipopt-kkt --example kkt_dump -- FILE [--analyse FIRST] [--dense] [--reps N]`

use ipopt_kkt::{KktSolver, LowerPattern};
use std::time::Instant;

/// As in the `wip` binary (`IPOPT_KKT_NO_HUGE_PAGES=1` compares without).
#[global_allocator]
static ALLOCATOR: ipopt_kkt::HugePageAllocator = ipopt_kkt::HugePageAllocator;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .ok_or("usage: kkt_dump FILE [--analyse FIRST] [--dense] [--reps N]")?;
    let (n, ia, ja, a, rhs) = read(path)?;
    let analysed = match args.iter().position(|a| a == "--analyse") {
        Some(i) => {
            let first = args.get(i + 1).ok_or("--analyse needs a file")?;
            let (n0, ia0, ja0, a0, _) = read(first)?;
            if n0 != n || ia0 != ia || ja0 != ja {
                return Err(format!("{first} has another pattern than {path}").into());
            }
            a0
        }
        None => a.clone(),
    };
    let nnz = ja.len();

    let pattern = LowerPattern::new(n, ia.clone(), ja.clone())?;
    let start = Instant::now();
    let cpu = cpu_time();
    let mut solver = KktSolver::analyse(pattern, &analysed)?;
    let analysis = start.elapsed();
    let analysis_cpu = cpu_time() - cpu;
    let start = Instant::now();
    let inertia = solver.factorize(&a)?;
    let factor = start.elapsed();
    let mut x = rhs.clone();
    let start = Instant::now();
    let report = solver.solve_in_place(&mut x)?;
    let solve = start.elapsed();
    println!(
        "n {n}, nnz {nnz}, nnz(L) {}: analysis {:.3} ms, factorisation {:.3} ms, solve {:.3} ms",
        solver.factor_nnz(),
        analysis.as_secs_f64() * 1e3,
        factor.as_secs_f64() * 1e3,
        solve.as_secs_f64() * 1e3
    );
    println!("analysis CPU time {:.3} ms", analysis_cpu * 1e3);
    println!(
        "inertia {inertia:?}, {} delayed pivots; solve {report:?}",
        solver.delayed_pivots()
    );
    println!("{:?}", solver.statistics());
    let reps: usize = args
        .iter()
        .position(|a| a == "--reps")
        .and_then(|i| args.get(i + 1))
        .and_then(|r| r.parse().ok())
        .unwrap_or(20);
    // Medians of the single runs, in this thread's CPU time: on a shared
    // machine means and wall-clock times wander.
    let median = |mut t: Vec<f64>| {
        t.sort_by(f64::total_cmp);
        t[t.len() / 2] * 1e3
    };
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps.max(1) {
        let start = cpu_time();
        solver.factorize(&a)?;
        times.push(cpu_time() - start);
    }
    println!("factorisation, median of {reps}: {:.3} ms", median(times));
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps.max(1) {
        x.copy_from_slice(&rhs);
        let start = cpu_time();
        solver.solve_in_place(&mut x)?;
        times.push(cpu_time() - start);
    }
    println!("solve, median of {reps}: {:.3} ms", median(times));

    if args.iter().any(|a| a == "--dense") {
        let mut dense = nalgebra::DMatrix::<f64>::zeros(n, n);
        for j in 0..n {
            for p in ia[j]..ia[j + 1] {
                dense[(ja[p], j)] = a[p];
                dense[(j, ja[p])] = a[p];
            }
        }
        let eig = nalgebra::SymmetricEigen::new(dense);
        let max = eig.eigenvalues.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let pos = eig.eigenvalues.iter().filter(|v| **v > 1e-14 * max).count();
        let neg = eig
            .eigenvalues
            .iter()
            .filter(|v| **v < -1e-14 * max)
            .count();
        let min_abs = eig
            .eigenvalues
            .iter()
            .fold(f64::INFINITY, |m, v| m.min(v.abs()));
        println!("dense: {pos} positive, {neg} negative, {} near zero; smallest |λ| {min_abs:.3e}, largest {max:.3e}", n - pos - neg);
    }
    Ok(())
}

/// The matrix file: 1-based upper CSR (order, entries, row pointers, column
/// indices, values) and the right-hand side, as 0-based `(n, ia, ja, a, rhs)`.
type Dump = (usize, Vec<usize>, Vec<usize>, Vec<f64>, Vec<f64>);

fn read(path: &str) -> Result<Dump, Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string(path)?;
    let mut tokens = text.split_whitespace();
    let mut next = || tokens.next().ok_or("file ends early");
    let n: usize = next()?.parse()?;
    let nnz: usize = next()?.parse()?;
    let ia: Vec<usize> = (0..=n)
        .map(|_| Ok(next()?.parse::<usize>()? - 1))
        .collect::<Result<_, Box<dyn std::error::Error>>>()?;
    let ja: Vec<usize> = (0..nnz)
        .map(|_| Ok(next()?.parse::<usize>()? - 1))
        .collect::<Result<_, Box<dyn std::error::Error>>>()?;
    let a: Vec<f64> = (0..nnz)
        .map(|_| Ok(next()?.parse::<f64>()?))
        .collect::<Result<_, Box<dyn std::error::Error>>>()?;
    let rhs: Vec<f64> = (0..n)
        .map(|_| Ok(next()?.parse::<f64>()?))
        .collect::<Result<_, Box<dyn std::error::Error>>>()?;
    Ok((n, ia, ja, a, rhs))
}

/// This thread's CPU time in seconds.
fn cpu_time() -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid, writable timespec.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.tv_sec as f64 + t.tv_nsec as f64 * 1e-9
}

//! The program's opt-in to IPOPT's per-thread CPU clock
//! (`ipopt::use_thread_cpu_clock`): it rebinds libipopt's `getrusage` and
//! nothing else; the program's own `getrusage` stays the C library's.

use ipopt::{Hs071, Options};
use std::ffi::c_void;

#[test]
fn the_opt_in_rebinds_libipopt_s_getrusage_alone() {
    assert!(
        !ipopt::cpu_clock_is_per_thread(),
        "rebound before the opt-in"
    );
    ipopt::use_thread_cpu_clock().expect("libipopt's getrusage is rebound");
    assert!(ipopt::cpu_clock_is_per_thread());
    assert_eq!(
        ipopt::use_thread_cpu_clock(),
        Ok(()),
        "a second call is harmless"
    );
    // SAFETY: lookups of loaded objects' symbols.
    let (program, c_library) = unsafe {
        let libc_handle = libc::dlopen(c"libc.so.6".as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD);
        (
            libc::dlsym(libc::RTLD_DEFAULT, c"getrusage".as_ptr()),
            libc::dlsym(libc_handle, c"getrusage".as_ptr()),
        )
    };
    assert_eq!(program, c_library, "the program's getrusage changed");
    let ours: unsafe extern "C" fn(libc::c_int, *mut libc::rusage) -> libc::c_int =
        ipopt::thread_getrusage;
    assert_ne!(program, ours as *mut c_void);
    // IPOPT solves with it and reports its CPU time.
    let solution = ipopt::solve(&mut Hs071, &Options::new(), None).unwrap();
    assert!(solution.status.is_success());
}

//! Raw FFI bindings to IPOPT's C interface (`IpStdCInterface.h`, IPOPT 3.11)
//! and to this crate's session shim (`shim/ipopt_session.h`).
//!
//! Generated at build time by bindgen from the header that pkg-config points
//! to (Debian's `coinor-libipopt-dev`). Only the functions and types of the
//! C interface and the shim are bound; everything here is `unsafe` to use.
//! The safe layer is the `ipopt` crate, which drives IPOPT through the shim.
//!
//! The shim (compiled by the build script with the system's C++ compiler)
//! keeps one `IpoptApplication` and one NLP object across solves and
//! re-optimises a problem of the previous solve's structure with IPOPT's
//! `warm_start_same_structure`: the C interface rebuilds the application,
//! its options registry and every structure for each solve. It uses the C
//! interface's callback types, and no C++ exception leaves it.
//!
//! `ApplicationReturnStatus` and `AlgorithmMode` are plain integer aliases
//! with one constant per C enumerator (`Solve_Succeeded`, `RegularMode`, ...),
//! so that an unexpected return code is a value, never undefined behaviour.
#![allow(non_upper_case_globals)]
#![allow(non_camel_case_types)]
#![allow(non_snake_case)]
#![allow(missing_docs)]
#![allow(clippy::all)]
#![deny(unsafe_op_in_unsafe_fn)]

include!(concat!(env!("OUT_DIR"), "/bindings.rs"));

/// The IPOPT version found at build time (pkg-config's `modversion`), e.g. `"3.11.9"`.
pub const IPOPT_VERSION: &str = env!("IPOPT_VERSION");

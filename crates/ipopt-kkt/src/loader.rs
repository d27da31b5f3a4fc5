//! Loads this crate's solver as a library IPOPT's Pardiso interface can use,
//! without making it any other library.
//!
//! The build script compiles `shim/pardiso_shim.c` into a tiny shared object
//! whose `pardisoinit`/`pardiso` forward to function pointers it is given;
//! its SONAME, `libipopt-kkt-shim.so`, is this crate's own, so it never
//! answers to another library's name. [`install`] writes the embedded bytes
//! to an anonymous in-memory file (`memfd_create`; a private temporary file
//! where that is unavailable), loads it with `RTLD_LOCAL` (its symbols join
//! no global scope) and registers [`crate::pardiso`]'s entry points. No file
//! on disk, `LD_LIBRARY_PATH` or working directory is involved, and a
//! `dlopen("libpardiso.so")` anywhere in the process still finds whatever it
//! found before. [`open_shim`] hands out references to the loaded shim: the
//! `ipopt` crate returns one to libipopt's `dlopen("libpardiso.so")` on a
//! thread whose solve uses this solver.

use crate::pardiso;
use crate::InstallError;
use std::ffi::{c_void, CStr, CString};
use std::io::Write;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::os::raw::c_int;
use std::sync::OnceLock;

/// The shim built by `build.rs`.
static SHIM: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/libpardiso_shim.so"));

/// The shim's SONAME (set by `build.rs`), unique to this crate.
pub const SHIM_SONAME: &CStr = c"libipopt-kkt-shim.so";

type InitFn =
    unsafe extern "C" fn(*mut c_void, *const c_int, *const c_int, *mut c_int, *mut f64, *mut c_int);
type PardisoFn = unsafe extern "C" fn(
    *mut *mut c_void,
    *const c_int,
    *const c_int,
    *const c_int,
    *const c_int,
    *const c_int,
    *const f64,
    *const c_int,
    *const c_int,
    *const c_int,
    *const c_int,
    *mut c_int,
    *const c_int,
    *mut f64,
    *mut f64,
    *mut c_int,
    *mut f64,
);
type RegisterFn = unsafe extern "C" fn(InitFn, PardisoFn);

/// The loaded shim: the path it was loaded from (which names it among the
/// loaded objects) and, for a memory file, the descriptor that keeps it.
struct Loaded {
    path: CString,
    _memory: Option<OwnedFd>,
}

static INSTALLED: OnceLock<Result<Loaded, InstallError>> = OnceLock::new();

/// Loads the shim once per process and registers the solver; later calls
/// return the first outcome. The shim is reachable only through
/// [`open_shim`]: nothing is registered under another library's name.
pub fn install() -> Result<(), InstallError> {
    INSTALLED
        .get_or_init(load)
        .as_ref()
        .map(|_| ())
        .map_err(Clone::clone)
}

/// A new reference to the loaded shim (installing it first), as `dlopen`
/// returns one: a handle whose `pardisoinit`, `pardiso` and
/// `pardiso_ipopt_newinterface` are this crate's solver. The handle is
/// never closed by this crate.
pub fn open_shim() -> Result<*mut c_void, InstallError> {
    let loaded = INSTALLED.get_or_init(load).as_ref().map_err(Clone::clone)?;
    // SAFETY: RTLD_NOLOAD only looks the shim up among the loaded objects
    // (by the name it was loaded under) and takes one more reference.
    let handle = unsafe { libc::dlopen(loaded.path.as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD) };
    if handle.is_null() {
        return Err(InstallError::Load(dlerror_message()));
    }
    Ok(handle)
}

/// Whether [`install`] has succeeded in this process.
pub fn is_installed() -> bool {
    matches!(INSTALLED.get(), Some(Ok(_)))
}

fn dlerror_message() -> String {
    // SAFETY: dlerror returns null or a NUL-terminated string owned by libc.
    let msg = unsafe { libc::dlerror() };
    if msg.is_null() {
        "unknown dlopen error".into()
    } else {
        // SAFETY: non-null, NUL-terminated.
        unsafe { CStr::from_ptr(msg) }
            .to_string_lossy()
            .into_owned()
    }
}

/// The shim in an anonymous memory file; `None` where memfd is unavailable.
fn shim_in_memory() -> Option<(OwnedFd, CString)> {
    // SAFETY: a valid NUL-terminated name and flags.
    let fd = unsafe { libc::memfd_create(SHIM_SONAME.as_ptr(), libc::MFD_CLOEXEC) };
    if fd < 0 {
        return None;
    }
    // SAFETY: a fresh descriptor we own.
    let owned = unsafe { OwnedFd::from_raw_fd(fd) };
    let mut file = std::fs::File::from(owned.try_clone().ok()?);
    file.write_all(SHIM).ok()?;
    let path = CString::new(format!("/proc/self/fd/{}", owned.as_raw_fd())).ok()?;
    Some((owned, path))
}

fn load() -> Result<Loaded, InstallError> {
    let temp_dir;
    let (memory, path) = match shim_in_memory() {
        Some(found) => (Some(found.0), found.1),
        None => {
            temp_dir = PrivateDir::new().map_err(|e| InstallError::Load(e.to_string()))?;
            (
                None,
                temp_dir
                    .write_shim()
                    .map_err(|e| InstallError::Load(e.to_string()))?,
            )
        }
    };
    // SAFETY: a valid path to a complete shared object. The handle is never
    // closed: IPOPT may call into it until the process ends.
    let handle = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    if handle.is_null() {
        return Err(InstallError::Load(dlerror_message()));
    }
    // SAFETY: the symbol, if present, is the shim's `kkt_shim_register` with this signature.
    let register = unsafe { libc::dlsym(handle, c"kkt_shim_register".as_ptr()) };
    if register.is_null() {
        return Err(InstallError::Load(
            "the shim has no kkt_shim_register".into(),
        ));
    }
    // SAFETY: the shim defines it as void(kkt_init_fn, kkt_pardiso_fn) with matching C types.
    unsafe {
        let register: RegisterFn = std::mem::transmute::<*mut c_void, RegisterFn>(register);
        register(pardiso::pardisoinit, pardiso::pardiso);
    }
    Ok(Loaded {
        path,
        _memory: memory,
    })
}

/// A private temporary directory for the shim where memfd is unavailable;
/// removed (with the file) once the shim is loaded.
struct PrivateDir(std::path::PathBuf);

impl PrivateDir {
    fn new() -> std::io::Result<Self> {
        use std::os::unix::fs::DirBuilderExt;
        let base = std::env::temp_dir();
        for attempt in 0..16u32 {
            let nanos = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.subsec_nanos())
                .unwrap_or(0);
            let dir = base.join(format!(
                "ipopt-kkt-{}-{nanos:x}-{attempt}",
                std::process::id()
            ));
            match std::fs::DirBuilder::new().mode(0o700).create(&dir) {
                Ok(()) => return Ok(PrivateDir(dir)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(e),
            }
        }
        Err(std::io::Error::other(
            "could not create a private temporary directory",
        ))
    }

    fn write_shim(&self) -> std::io::Result<CString> {
        let path = self.0.join(SHIM_SONAME.to_string_lossy().as_ref());
        std::fs::write(&path, SHIM)?;
        CString::new(path.into_os_string().into_encoded_bytes())
            .map_err(|_| std::io::Error::other("temporary path contains a NUL byte"))
    }
}

impl Drop for PrivateDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

//! Makes IPOPT's `dlopen("libpardiso.so")` find this crate's solver.
//!
//! The build script compiles `shim/pardiso_shim.c` into a tiny shared object
//! whose SONAME is `libpardiso.so` and whose `pardisoinit`/`pardiso` forward
//! to function pointers it is given. [`install`] writes the embedded bytes to
//! an anonymous in-memory file (`memfd_create`; a private temporary file where
//! that is unavailable), loads it and registers [`crate::pardiso`]'s entry
//! points. glibc's `dlopen` returns an already loaded object whose SONAME
//! matches the requested name, so IPOPT's loader gets the shim without any
//! file on disk, `LD_LIBRARY_PATH` or working directory involved.

use crate::pardiso;
use crate::InstallError;
use std::ffi::{c_void, CStr, CString};
use std::io::Write;
use std::os::fd::{AsRawFd, FromRawFd, OwnedFd};
use std::os::raw::c_int;
use std::sync::OnceLock;

/// The shim built by `build.rs`.
static SHIM: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/libpardiso_shim.so"));

/// The name IPOPT 3.11's loader asks for (`PARDISOLIBNAME`).
const PARDISO_NAME: &CStr = c"libpardiso.so";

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

static INSTALLED: OnceLock<Result<(), InstallError>> = OnceLock::new();

/// Loads the shim once per process and registers the solver; later calls
/// return the first outcome. After `Ok`, IPOPT's option `linear_solver
/// pardiso` selects this crate's solver.
pub fn install() -> Result<(), InstallError> {
    INSTALLED.get_or_init(load).clone()
}

/// Whether [`install`] has succeeded in this process.
pub fn is_installed() -> bool {
    matches!(INSTALLED.get(), Some(Ok(())))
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
    let fd = unsafe { libc::memfd_create(c"libpardiso.so".as_ptr(), libc::MFD_CLOEXEC) };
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

fn load() -> Result<(), InstallError> {
    // SAFETY: dlopen with RTLD_NOLOAD only looks up already loaded objects.
    let existing =
        unsafe { libc::dlopen(PARDISO_NAME.as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD) };
    if !existing.is_null() {
        // SAFETY: a handle just returned by dlopen; the lookup reads its symbol table.
        let ours = unsafe { !libc::dlsym(existing, c"kkt_shim_register".as_ptr()).is_null() };
        // SAFETY: drops the reference NOLOAD took.
        unsafe { libc::dlclose(existing) };
        if !ours {
            return Err(InstallError::ForeignPardiso);
        }
    }

    let temp_dir;
    let (_fd, path) = match shim_in_memory() {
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

    // Check what IPOPT will get: the same object, by its SONAME.
    // SAFETY: as above, lookup only.
    let by_name =
        unsafe { libc::dlopen(PARDISO_NAME.as_ptr(), libc::RTLD_NOW | libc::RTLD_NOLOAD) };
    if by_name.is_null() {
        return Err(InstallError::Load(
            "the loaded shim is not found under the name libpardiso.so".into(),
        ));
    }
    // SAFETY: drops the reference NOLOAD took.
    unsafe { libc::dlclose(by_name) };
    if by_name != handle {
        return Err(InstallError::ForeignPardiso);
    }
    Ok(())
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
        let path = self.0.join("libpardiso.so");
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

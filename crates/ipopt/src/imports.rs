//! Rebinding one of libipopt's own imports, and nothing else.
//!
//! A shared library calls the functions of other libraries (`getrusage`,
//! `dlopen`) through its global offset table: one slot per imported symbol,
//! filled by the dynamic linker. [`rebind`] writes another function's address
//! into libipopt's slots for one symbol, so that libipopt's calls reach it
//! while every other object of the program (the executable, libc itself,
//! MUMPS, the C++ runtime) keeps calling the C library's. Unlike a
//! definition of the symbol in the program (which the dynamic linker would
//! bind every library to), it changes one library's calls, only when asked,
//! and can be checked with [`bound_to`].
//!
//! The slots are found from libipopt's dynamic section (its `DT_JMPREL` and
//! `DT_RELA` relocations of type `JUMP_SLOT` or `GLOB_DAT` against the
//! symbol). Slots inside the `PT_GNU_RELRO` segment, which the loader made
//! read-only, are unprotected for the write and protected again after it.
//! Each write is one aligned pointer store, so a thread calling through the
//! slot at that moment reaches either the old or the new function.
//!
//! Tested where libipopt is linked (a unit-test binary that never solves
//! does not load it): `tests/thread_clock.rs` and `tests/process_effects.rs`.

use std::ffi::{c_void, CStr};
use std::os::raw::c_int;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Why an import of libipopt could not be rebound.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum RebindError {
    /// libipopt is not among the program's loaded objects (or has no dynamic section).
    #[error("libipopt is not loaded in this program")]
    LibraryNotFound,
    /// libipopt does not import the symbol (a build of IPOPT that never calls it).
    #[error("libipopt does not import `{symbol}`")]
    NoSuchImport {
        /// The symbol's name.
        symbol: String,
    },
    /// `mprotect` refused to make a read-only slot writable.
    #[error("cannot write libipopt's slot of `{symbol}`: {reason}")]
    Protect {
        /// The symbol's name.
        symbol: String,
        /// The operating system's reason.
        reason: String,
    },
    /// The relocation format of this processor is not read here.
    #[error("rebinding libipopt's imports is not supported on this processor")]
    Unsupported,
}

// The ELF structures read here (64-bit, as laid out in memory).
#[repr(C)]
struct Dyn {
    tag: i64,
    val: u64,
}
#[repr(C)]
struct Rela {
    offset: u64,
    info: u64,
    addend: i64,
}
#[repr(C)]
struct Sym {
    name: u32,
    info: u8,
    other: u8,
    shndx: u16,
    value: u64,
    size: u64,
}

const DT_NULL: i64 = 0;
const DT_PLTRELSZ: i64 = 2;
const DT_STRTAB: i64 = 5;
const DT_SYMTAB: i64 = 6;
const DT_RELA: i64 = 7;
const DT_RELASZ: i64 = 8;
const DT_PLTREL: i64 = 20;
const DT_JMPREL: i64 = 23;

/// The relocation types of an import's slot: (`JUMP_SLOT`, `GLOB_DAT`).
#[cfg(target_arch = "x86_64")]
const SLOT_TYPES: Option<(u32, u32)> = Some((7, 6));
#[cfg(target_arch = "aarch64")]
const SLOT_TYPES: Option<(u32, u32)> = Some((1026, 1025));
#[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
const SLOT_TYPES: Option<(u32, u32)> = None;

/// libipopt as loaded: its load address, dynamic section and read-only range.
struct Object {
    base: usize,
    dynamic: usize,
    relro: Option<(usize, usize)>,
}

/// The loaded object holding `address`, found by `dl_iterate_phdr`.
fn object_containing(address: usize) -> Option<Object> {
    struct Search {
        address: usize,
        found: Option<Object>,
    }
    /// # Safety
    /// Called by `dl_iterate_phdr` alone, with a valid `info` and the
    /// `Search` given to it as `data`.
    unsafe extern "C" fn visit(
        info: *mut libc::dl_phdr_info,
        _size: libc::size_t,
        data: *mut c_void,
    ) -> c_int {
        // SAFETY: dl_iterate_phdr passes a valid info and our `data`.
        let (info, search) = unsafe { (&*info, &mut *data.cast::<Search>()) };
        let base = info.dlpi_addr as usize;
        // SAFETY: the loader's program headers of this object.
        let phdrs = unsafe { std::slice::from_raw_parts(info.dlpi_phdr, info.dlpi_phnum.into()) };
        let range = |p: &libc::Elf64_Phdr| {
            let start = base + p.p_vaddr as usize;
            (start, start + p.p_memsz as usize)
        };
        let holds = phdrs.iter().any(|p| {
            let (start, end) = range(p);
            p.p_type == libc::PT_LOAD && (start..end).contains(&search.address)
        });
        if !holds {
            return 0;
        }
        search.found = phdrs
            .iter()
            .find(|p| p.p_type == libc::PT_DYNAMIC)
            .map(|d| Object {
                base,
                dynamic: range(d).0,
                relro: phdrs
                    .iter()
                    .find(|p| p.p_type == libc::PT_GNU_RELRO)
                    .map(range),
            });
        1
    }
    let mut search = Search {
        address,
        found: None,
    };
    // SAFETY: `visit` only reads the headers it is given and writes `search`.
    unsafe { libc::dl_iterate_phdr(Some(visit), (&raw mut search).cast()) };
    search.found
}

/// libipopt: the object that defines IPOPT's C interface.
fn libipopt() -> Option<Object> {
    // SAFETY: a NUL-terminated name; RTLD_DEFAULT searches the global scope.
    let entry = unsafe { libc::dlsym(libc::RTLD_DEFAULT, c"CreateIpoptProblem".as_ptr()) };
    (!entry.is_null())
        .then(|| object_containing(entry as usize))
        .flatten()
}

/// libipopt's slots for one symbol.
struct Slots {
    /// Their addresses (none when libipopt imports it not).
    addresses: Vec<*mut usize>,
    /// libipopt's read-only range (`PT_GNU_RELRO`), if any.
    relro: Option<(usize, usize)>,
}

/// libipopt's slots for `symbol`.
fn slots(symbol: &CStr) -> Result<Slots, RebindError> {
    let (jump_slot, glob_dat) = SLOT_TYPES.ok_or(RebindError::Unsupported)?;
    let lib = libipopt().ok_or(RebindError::LibraryNotFound)?;
    // Pointers in the dynamic section: the loader has relocated them on most
    // systems; an unrelocated one is an offset from the load address.
    let at = |v: u64| {
        let v = v as usize;
        if v < lib.base {
            lib.base + v
        } else {
            v
        }
    };
    let (mut strtab, mut symtab) = (0, 0);
    let (mut jmprel, mut pltrelsz, mut pltrel, mut rela, mut relasz) = (0, 0, 0, 0, 0);
    let mut entry = lib.dynamic as *const Dyn;
    // SAFETY: the dynamic section is an array ending in DT_NULL, mapped for the object's life.
    unsafe {
        while (*entry).tag != DT_NULL {
            let d = &*entry;
            match d.tag {
                DT_STRTAB => strtab = at(d.val),
                DT_SYMTAB => symtab = at(d.val),
                DT_JMPREL => jmprel = at(d.val),
                DT_PLTRELSZ => pltrelsz = d.val as usize,
                DT_PLTREL => pltrel = d.val as i64,
                DT_RELA => rela = at(d.val),
                DT_RELASZ => relasz = d.val as usize,
                _ => {}
            }
            entry = entry.add(1);
        }
    }
    if strtab == 0 || symtab == 0 {
        return Err(RebindError::LibraryNotFound);
    }
    let mut tables = vec![(rela, relasz)];
    if pltrel == DT_RELA {
        tables.push((jmprel, pltrelsz));
    }
    let mut found = Vec::new();
    for (table, size) in tables.into_iter().filter(|&(t, _)| t != 0) {
        // SAFETY: the loader's relocation table of `size` bytes.
        let relocations = unsafe {
            std::slice::from_raw_parts(table as *const Rela, size / std::mem::size_of::<Rela>())
        };
        for r in relocations {
            let kind = (r.info & 0xffff_ffff) as u32;
            if kind != jump_slot && kind != glob_dat {
                continue;
            }
            // SAFETY: the relocation's symbol index is within the symbol
            // table, whose names are NUL-terminated strings of the string table.
            let name = unsafe {
                let sym = &*(symtab as *const Sym).add((r.info >> 32) as usize);
                CStr::from_ptr((strtab + sym.name as usize) as *const std::os::raw::c_char)
            };
            if name == symbol {
                found.push((lib.base + r.offset as usize) as *mut usize);
            }
        }
    }
    Ok(Slots {
        addresses: found,
        relro: lib.relro,
    })
}

/// Whether every one of libipopt's slots for `symbol` holds `function`.
pub(crate) fn bound_to(symbol: &CStr, function: usize) -> bool {
    match slots(symbol) {
        Ok(Slots { addresses, .. }) => {
            !addresses.is_empty()
                && addresses.iter().all(|&slot| {
                    // SAFETY: a mapped, aligned slot of libipopt's offset table.
                    unsafe { AtomicUsize::from_ptr(slot) }.load(Ordering::Acquire) == function
                })
        }
        Err(_) => false,
    }
}

/// Makes libipopt's calls of `symbol` reach `function` (see the module docs).
///
/// # Safety
///
/// `function` must be the address of a function with the C signature and
/// behaviour libipopt expects of `symbol`, valid for the rest of the process.
pub(crate) unsafe fn rebind(symbol: &CStr, function: usize) -> Result<(), RebindError> {
    let Slots {
        addresses: found,
        relro,
    } = slots(symbol)?;
    if found.is_empty() {
        return Err(RebindError::NoSuchImport {
            symbol: symbol.to_string_lossy().into_owned(),
        });
    }
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) }.max(4096) as usize;
    for slot in found {
        let read_only = relro.is_some_and(|(start, end)| (start..end).contains(&(slot as usize)));
        let page_start = (slot as usize & !(page - 1)) as *mut c_void;
        let protect = |flags: c_int| {
            // SAFETY: the page holding the slot is mapped (it is part of libipopt).
            if unsafe { libc::mprotect(page_start, page, flags) } == 0 {
                Ok(())
            } else {
                Err(RebindError::Protect {
                    symbol: symbol.to_string_lossy().into_owned(),
                    reason: std::io::Error::last_os_error().to_string(),
                })
            }
        };
        if read_only {
            protect(libc::PROT_READ | libc::PROT_WRITE)?;
        }
        // SAFETY: a mapped, writable, aligned slot; one atomic store.
        unsafe { AtomicUsize::from_ptr(slot) }.store(function, Ordering::Release);
        if read_only {
            protect(libc::PROT_READ)?;
        }
    }
    Ok(())
}

//! A global allocator that asks Linux for transparent huge pages on large
//! allocations.
//!
//! The analysis of a large KKT matrix touches a lot of fresh memory once:
//! at N = 10240 (order 204784) about 95 MB, 23 k page faults, and on this
//! project's virtual machine a fault costs about 3–5 µs (a third of the
//! analysis was system time). Debian's kernels default to huge pages only
//! where a program asks for them (`/sys/kernel/mm/transparent_hugepage/enabled`
//! = `madvise`), and most of that memory is allocated inside faer, which
//! the solver cannot hand buffers to. So the advice is given where every
//! allocation passes: the program's global allocator.
//!
//! [`HugePageAllocator`] is the system allocator plus one `madvise(…,
//! MADV_HUGEPAGE)` on the 2 MiB-aligned interior of every allocation of at
//! least [`MIN_ADVISED`] bytes, before anything touches it. Smaller
//! allocations, and every free, are the system allocator's alone. A program
//! opts in with
//!
//! ```
//! #[global_allocator]
//! static ALLOCATOR: ipopt_kkt::HugePageAllocator = ipopt_kkt::HugePageAllocator;
//! # fn main() {}
//! ```
//!
//! as the `wip` binary and the benchmarks do. `IPOPT_KKT_NO_HUGE_PAGES=1`
//! in the environment turns the advice off (for comparisons). Where the
//! kernel has no huge pages to give, `madvise` fails or the kernel falls
//! back to small pages: nothing changes but the speed.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU8, Ordering};

/// The size of an x86-64 transparent huge page.
const HUGE_PAGE: usize = 2 << 20;

/// Allocations from this size on are advised: two huge pages, so that the
/// aligned interior holds at least one whatever the start address.
pub const MIN_ADVISED: usize = 2 * HUGE_PAGE;

/// The global allocator of the module docs.
#[derive(Debug, Clone, Copy, Default)]
pub struct HugePageAllocator;

/// The huge-page-aligned part `[start, end)` of the allocation at `addr` of
/// `len` bytes, if it holds a whole huge page.
fn aligned_interior(addr: usize, len: usize) -> Option<(usize, usize)> {
    let start = addr.checked_next_multiple_of(HUGE_PAGE)?;
    let end = addr.checked_add(len)? / HUGE_PAGE * HUGE_PAGE;
    (end > start).then_some((start, end))
}

/// Whether advice is wanted: read once, without allocating (this runs
/// inside the allocator).
fn advice_enabled() -> bool {
    // 0: not read yet, 1: on, 2: off.
    static STATE: AtomicU8 = AtomicU8::new(0);
    match STATE.load(Ordering::Relaxed) {
        1 => true,
        2 => false,
        _ => {
            // Set at all turns the advice off, as `IPOPT_KKT_NO_SIMD` turns
            // off the vector kernels. `getenv`, unlike `std::env::var_os`,
            // allocates nothing.
            // SAFETY: the name is a NUL-terminated literal; the result is
            // only compared with null.
            let off = !unsafe { libc::getenv(c"IPOPT_KKT_NO_HUGE_PAGES".as_ptr()) }.is_null();
            STATE.store(if off { 2 } else { 1 }, Ordering::Relaxed);
            !off
        }
    }
}

/// In words, what [`HugePageAllocator`] does in this process: whether the
/// environment turned it off and which transparent-huge-page mode the
/// kernel is in (for `wip doctor`; it says nothing about whether this
/// program's global allocator is a [`HugePageAllocator`]).
pub fn huge_page_advice() -> String {
    let mode = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled")
        .ok()
        .and_then(|s| {
            let start = s.find('[')? + 1;
            let end = s[start..].find(']')? + start;
            Some(s[start..end].to_string())
        });
    match (advice_enabled(), mode.as_deref()) {
        (false, _) => "off (IPOPT_KKT_NO_HUGE_PAGES is set)".into(),
        (true, Some("never")) => {
            "asked for, but the kernel gives none (transparent_hugepage: never)".into()
        }
        (true, Some(mode)) => format!(
            "asked for on allocations of {} MiB or more (kernel mode: {mode})",
            MIN_ADVISED >> 20
        ),
        (true, None) => "asked for, but this kernel reports no transparent huge pages".into(),
    }
}

/// Advises huge pages for the allocation at `ptr` of `len` bytes, if it is
/// large enough. Returns whether `madvise` was called and succeeded.
fn advise(ptr: *mut u8, len: usize) -> bool {
    if ptr.is_null() || len < MIN_ADVISED || !advice_enabled() {
        return false;
    }
    let Some((start, end)) = aligned_interior(ptr as usize, len) else {
        return false;
    };
    // SAFETY: `[start, end)` lies inside the allocation just made, which
    // this program owns; MADV_HUGEPAGE changes how the kernel backs those
    // pages, never their contents.
    unsafe { libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE) == 0 }
}

// SAFETY: every method forwards to `System` with the same arguments and
// returns its answer; the advice only changes how untouched pages are backed.
unsafe impl GlobalAlloc for HugePageAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        let ptr = unsafe { System.alloc(layout) };
        advise(ptr, layout.size());
        ptr
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        let ptr = unsafe { System.alloc_zeroed(layout) };
        advise(ptr, layout.size());
        ptr
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        let moved = unsafe { System.realloc(ptr, layout, new_size) };
        advise(moved, new_size);
        moved
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, forwarded.
        unsafe { System.dealloc(ptr, layout) }
    }
}

thread_local! {
    /// How many [`fallible`] sections this thread is in.
    static FALLIBLE: Cell<usize> = const { Cell::new(0) };
}

/// Whether this thread is inside a [`fallible`] section (false while its
/// thread-locals are being torn down).
fn in_fallible_section() -> bool {
    FALLIBLE.try_with(|d| d.get() > 0).unwrap_or(false)
}

/// Run `f` with this thread's failed allocations reported to their caller:
/// inside it, an allocation the system refuses returns null (so that
/// `Vec::try_reserve` gives its error) even under [`ExitOnOutOfMemory`].
/// Sections nest. Everything else `f` allocates infallibly still ends the
/// process if it fails, so a section holds the fallible calls only.
pub fn fallible<R>(f: impl FnOnce() -> R) -> R {
    struct Leave;
    impl Drop for Leave {
        fn drop(&mut self) {
            let _ = FALLIBLE.try_with(|d| d.set(d.get() - 1));
        }
    }
    let _ = FALLIBLE.try_with(|d| d.set(d.get() + 1));
    let _leave = Leave;
    f()
}

/// Room for `total` elements in `v` (empty or not), or
/// [`crate::KktError::OutOfMemory`] naming `what` and the bytes asked for.
pub(crate) fn reserve<T>(v: &mut Vec<T>, total: usize, what: &str) -> Result<(), crate::KktError> {
    let more = total.saturating_sub(v.len());
    fallible(|| v.try_reserve(more)).map_err(|_| {
        crate::KktError::OutOfMemory(format!(
            "{what}: {} MiB",
            (total as f64 * std::mem::size_of::<T>() as f64 / (1 << 20) as f64).ceil()
        ))
    })
}

/// `len` copies of `value` in a new vector, or
/// [`crate::KktError::OutOfMemory`] naming `what`.
pub(crate) fn filled<T: Clone>(
    len: usize,
    value: T,
    what: &str,
) -> Result<Vec<T>, crate::KktError> {
    let mut v = Vec::new();
    reserve(&mut v, len, what)?;
    v.resize(len, value);
    Ok(v)
}

/// [`HugePageAllocator`] for a program's global allocator: an allocation the
/// system refuses outside a [`fallible`] section writes `message` to the
/// standard error and ends the process at once with `_exit(code)`, instead
/// of Rust's abort (SIGABRT, exit status 134, after "memory allocation of N
/// bytes failed"). Nothing runs after it: no destructors, no further
/// allocation; files being written are left as temporaries, never renamed.
///
/// ```
/// #[global_allocator]
/// static ALLOCATOR: ipopt_kkt::ExitOnOutOfMemory = ipopt_kkt::ExitOnOutOfMemory {
///     message: "my-tool: out of memory\n",
///     code: 2,
/// };
/// # fn main() {}
/// ```
#[derive(Debug, Clone, Copy)]
pub struct ExitOnOutOfMemory {
    /// Written to the standard error as is (end it with a newline).
    pub message: &'static str,
    /// The exit status.
    pub code: i32,
}

impl ExitOnOutOfMemory {
    /// `ptr` when it is an allocation, else the end of the process (unless
    /// inside a [`fallible`] section).
    fn checked(&self, ptr: *mut u8) -> *mut u8 {
        if ptr.is_null() && !in_fallible_section() {
            // SAFETY: writing a static buffer to fd 2 and `_exit` are
            // async-signal-safe and allocate nothing.
            unsafe {
                libc::write(2, self.message.as_ptr().cast(), self.message.len());
                libc::_exit(self.code);
            }
        }
        ptr
    }
}

// SAFETY: every method forwards to `HugePageAllocator` with the same
// arguments and returns its answer, or ends the process.
unsafe impl GlobalAlloc for ExitOnOutOfMemory {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        self.checked(unsafe { HugePageAllocator.alloc(layout) })
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        self.checked(unsafe { HugePageAllocator.alloc_zeroed(layout) })
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller's contract, forwarded.
        self.checked(unsafe { HugePageAllocator.realloc(ptr, layout, new_size) })
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract, forwarded.
        unsafe { HugePageAllocator.dealloc(ptr, layout) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_advised_range_is_whole_huge_pages_inside_the_allocation() {
        let cases = [
            (0usize, 4 * HUGE_PAGE),
            (16, 4 * HUGE_PAGE),
            (HUGE_PAGE - 16, 2 * HUGE_PAGE),
            (HUGE_PAGE + 4096, 3 * HUGE_PAGE + 7),
            (12345, MIN_ADVISED),
        ];
        for (addr, len) in cases {
            let (start, end) = aligned_interior(addr, len).expect("room for a huge page");
            assert!(start >= addr && end <= addr + len, "{addr} {len}");
            assert_eq!(start % HUGE_PAGE, 0);
            assert_eq!(end % HUGE_PAGE, 0);
            // Nothing larger fits: one more page on either side leaves the allocation.
            assert!(start - addr < HUGE_PAGE && addr + len - end < HUGE_PAGE);
        }
        // Too small or straddling: nothing to advise, and no overflow at the top.
        assert_eq!(aligned_interior(16, HUGE_PAGE), None);
        assert_eq!(aligned_interior(HUGE_PAGE - 16, HUGE_PAGE + 8), None);
        assert_eq!(aligned_interior(usize::MAX - 10, 100), None);
    }

    #[test]
    fn a_refused_reservation_is_an_out_of_memory_error() {
        // A terabyte: more than this machine can give (and no capacity overflow).
        let mut v: Vec<f64> = Vec::new();
        match reserve(&mut v, 1 << 59, "a test buffer") {
            Err(crate::KktError::OutOfMemory(m)) => assert!(m.contains("a test buffer"), "{m}"),
            other => panic!("{other:?}"),
        }
        assert!(filled(1 << 59, 0u64, "x").is_err());
        assert_eq!(filled(3, 7u8, "x").unwrap(), [7, 7, 7]);
        // Sections nest and end.
        fallible(|| fallible(|| assert!(in_fallible_section())));
        assert!(!in_fallible_section());
    }

    #[test]
    fn large_allocations_are_advised_and_usable() {
        let a = HugePageAllocator;
        let layout = Layout::from_size_align(3 * MIN_ADVISED, 8).unwrap();
        // SAFETY: a non-zero layout; the memory is written, read and freed
        // with the same layout.
        unsafe {
            let p = a.alloc_zeroed(layout);
            assert!(!p.is_null());
            assert!(p.add(layout.size() - 1).read() == 0);
            p.add(12345).write(7);
            let q = a.realloc(p, layout, 4 * MIN_ADVISED);
            assert!(!q.is_null());
            assert_eq!(q.add(12345).read(), 7);
            a.dealloc(q, Layout::from_size_align(4 * MIN_ADVISED, 8).unwrap());
        }
        // The advice itself: whole huge pages of an anonymous mapping (what
        // glibc gives allocations this large) take it wherever the kernel
        // has transparent huge pages at all.
        let thp = std::fs::read_to_string("/sys/kernel/mm/transparent_hugepage/enabled")
            .unwrap_or_default();
        let mut v: Vec<u8> = Vec::with_capacity(3 * MIN_ADVISED);
        let advised = advise(v.as_mut_ptr(), v.capacity());
        if advice_enabled() && (thp.contains("[madvise]") || thp.contains("[always]")) {
            assert!(advised, "madvise refused on a kernel with THP {thp:?}");
        }
        assert!(huge_page_advice().contains("MiB") || !advice_enabled() || !thp.contains('['));
        // Small allocations are left alone.
        let mut small: Vec<u8> = Vec::with_capacity(MIN_ADVISED - 1);
        assert!(!advise(small.as_mut_ptr(), small.capacity()));
    }
}

//! Large buffers on transparent huge pages (README, "Performance"; benchmarks/README.md,
//! "Fresh memory on this machine"): the extension's allocator is the system's, and an
//! allocation of [`HUGE_MIN`] bytes or more is advised `MADV_HUGEPAGE` (its 2 MiB-aligned
//! interior), as numpy advises its large arrays. Where the kernel's transparent huge
//! pages are in `madvise` mode (Ubuntu's and Debian's default) a run's event log,
//! trajectory and swarm buffers then take one page fault per 2 MiB instead of one per
//! 4 KiB. In `never` mode the advice changes nothing; in `always` mode the pages are
//! huge anyway, and the advice only lets the kernel compact memory at a fault to find
//! one (`defrag = madvise`, the default). `ETSMC_HUGE_PAGES=0` turns it off. The advice
//! is a hint about how to back the pages: it changes no byte of them.
//!
//! The advice belongs to the address range, not to the block: a block glibc carved out
//! of its heap (not mapped on its own) leaves the range advised after it is freed, and
//! later small blocks there may be backed by huge pages too (memory, never values).
//! A growing block is moved by this allocator (a new advised block, the bytes copied,
//! the old one freed): glibc's own `realloc` would try to `mremap` the mapping, which
//! the advice has split, and then copy into pages not yet advised.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicBool, Ordering};

/// Allocations below this are left alone (numpy's threshold too).
pub const HUGE_MIN: usize = 4 << 20;

/// A transparent huge page (x86-64 and aarch64 with 4 KiB base pages).
const HUGE_PAGE: usize = 2 << 20;

/// Whether large allocations are advised (`ETSMC_HUGE_PAGES=0` at import: not).
static ON: AtomicBool = AtomicBool::new(true);

/// Reads `ETSMC_HUGE_PAGES` once, when the module is imported.
pub fn configure() {
    let off = std::env::var_os("ETSMC_HUGE_PAGES").is_some_and(|v| v == "0");
    ON.store(!off, Ordering::Relaxed);
}

/// Whether large allocations are advised now.
pub fn enabled() -> bool {
    cfg!(target_os = "linux") && ON.load(Ordering::Relaxed)
}

/// The system allocator, advising huge pages for large blocks.
pub struct HugePages;

// SAFETY: every block comes from and goes back to `System` unchanged; the advice touches
// no byte of the block and no allocator metadata.
unsafe impl GlobalAlloc for HugePages {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: the caller's contract for `layout`, passed on.
        let p = unsafe { System.alloc(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: as `alloc`.
        let p = unsafe { System.alloc_zeroed(layout) };
        advise(p, layout.size());
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System` with `layout` (this allocator's blocks are its).
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if new_size > layout.size() && new_size >= HUGE_MIN && enabled() {
            // SAFETY: the caller guarantees that `new_size`, rounded up to the alignment,
            // does not overflow `isize`, and the alignment is `layout`'s, a valid one.
            let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
            // SAFETY: `new_layout` has a non-zero size.
            let p = unsafe { self.alloc(new_layout) };
            if !p.is_null() {
                // SAFETY: `ptr` holds `layout.size()` bytes, fewer than the new block's,
                // and the two blocks are distinct; `ptr` came from this allocator with
                // `layout`, and is not used again.
                unsafe {
                    core::ptr::copy_nonoverlapping(ptr, p, layout.size());
                    self.dealloc(ptr, layout);
                }
            }
            return p;
        }
        // SAFETY: as `dealloc`, and the caller's contract for `new_size`.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        advise(p, new_size);
        p
    }
}

/// Advises the 2 MiB pages inside `[p, p + size)`, for a block of [`HUGE_MIN`] or more.
#[inline]
fn advise(p: *mut u8, size: usize) {
    if p.is_null() || size < HUGE_MIN || !enabled() {
        return;
    }
    let start = (p as usize).next_multiple_of(HUGE_PAGE);
    let end = (p as usize + size) / HUGE_PAGE * HUGE_PAGE;
    if end > start {
        madvise_huge(start, end - start);
    }
}

#[cfg(target_os = "linux")]
fn madvise_huge(start: usize, len: usize) {
    /// `MADV_HUGEPAGE` of Linux's `<asm-generic/mman-common.h>`.
    const MADV_HUGEPAGE: i32 = 14;
    unsafe extern "C" {
        fn madvise(addr: *mut core::ffi::c_void, len: usize, advice: i32) -> i32;
    }
    // SAFETY: `[start, start + len)` lies inside a block this process owns, aligned to
    // pages; `MADV_HUGEPAGE` only says how to back its pages (no byte changes, nothing is
    // unmapped). A refusal (a kernel without transparent huge pages) leaves them as they
    // are, so the result is not needed.
    unsafe {
        madvise(start as *mut core::ffi::c_void, len, MADV_HUGEPAGE);
    }
}

#[cfg(not(target_os = "linux"))]
fn madvise_huge(_: usize, _: usize) {}

#[cfg(test)]
mod tests {
    use super::*;

    /// The flags of the mapping that holds address `a` (`/proc/self/smaps`), if any.
    #[cfg(target_os = "linux")]
    fn vm_flags(a: usize) -> Option<String> {
        let smaps = std::fs::read_to_string("/proc/self/smaps").ok()?;
        let mut inside = false;
        for line in smaps.lines() {
            if let Some((range, _)) = line.split_once(' ')
                && let Some((lo, hi)) = range.split_once('-')
                && let (Ok(lo), Ok(hi)) =
                    (usize::from_str_radix(lo, 16), usize::from_str_radix(hi, 16))
            {
                inside = (lo..hi).contains(&a);
            } else if inside && let Some(flags) = line.strip_prefix("VmFlags:") {
                return Some(flags.trim().to_owned());
            }
        }
        None
    }

    /// The tests that read or set [`ON`] run one at a time.
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

    /// A growing block keeps its bytes and is advised where it moved to.
    #[test]
    fn large_blocks_keep_their_bytes_through_a_realloc() {
        let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let n = HUGE_MIN;
        let mut v: Vec<u64> = Vec::with_capacity(n);
        v.extend(0..n as u64);
        v.reserve(8 * n); // a realloc of an advised block, to 72 * 4 MiB
        v.extend((0..n as u64).rev());
        assert!(v[..n].iter().enumerate().all(|(i, &x)| x == i as u64));
        assert!(v[n..].iter().rev().enumerate().all(|(i, &x)| x == i as u64));
        #[cfg(target_os = "linux")]
        if std::path::Path::new("/sys/kernel/mm/transparent_hugepage/enabled").exists() {
            let flags = vm_flags(v.as_ptr() as usize + 4 * n * 8).expect("mapped");
            assert!(
                flags.split(' ').any(|f| f == "hg"),
                "flags of the grown block: {flags}"
            );
        }
    }

    /// The test binary uses this allocator too (`lib.rs`): a large block's interior is
    /// advised (the kernel's `hg` flag on its mapping), and not when turned off. The
    /// blocks are larger than glibc's largest threshold for mapping a block on its own
    /// (32 MiB), so each is a fresh mapping, and "off" is tried first, so that it cannot
    /// see the range "on" advised.
    #[cfg(target_os = "linux")]
    #[test]
    fn large_blocks_are_advised_unless_turned_off() {
        if !std::path::Path::new("/sys/kernel/mm/transparent_hugepage/enabled").exists() {
            return; // a kernel without transparent huge pages refuses the advice
        }
        let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
        let advised = |on: bool| {
            ON.store(on, Ordering::Relaxed);
            let block: Vec<u8> = Vec::with_capacity(64 << 20);
            let flags = vm_flags(block.as_ptr() as usize + (32 << 20)).expect("mapped");
            flags.split(' ').any(|f| f == "hg")
        };
        let (off, on) = (advised(false), advised(true));
        assert!(!off, "ETSMC_HUGE_PAGES=0: no advice");
        assert!(on, "a large block is advised");
    }
}

//! The memory check before a dense allocation, and the page-size advice for large
//! randomly read buffers.
//!
//! A dense `2N × 2N` stiffness takes `32 N²` bytes; at `N = 10⁶` that is 32 TB and the
//! allocator aborts the process. [`check_dense`] compares the bytes a dense path needs
//! with [`available_bytes`] before allocating and refuses with an
//! [`InputError`] naming the size. Cost: one read of `/proc/meminfo`.
//!
//! [`advise_huge_pages`] asks Linux to back the whole 2 MiB pages inside a buffer with
//! transparent huge pages: one TLB entry covers 2 MiB instead of 4 KiB, which matters
//! for random reads of a large array (the crack vector in the intersection sweep) on a
//! virtual machine, where a TLB miss costs a nested page walk. Only the buffer's own
//! aligned 2 MiB ranges are advised, so no neighbouring allocation grows. Cost: one
//! system call.

use crate::error::{InputError, human_bytes};

/// Memory available to new allocations, bytes (`MemAvailable` of `/proc/meminfo`), or
/// `None` where the operating system does not say.
pub fn available_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// Bytes of `count` dense `rows × cols` f64 matrices, saturating at `u64::MAX`.
pub fn dense_matrix_bytes(rows: usize, cols: usize, count: usize) -> u64 {
    (rows as u64)
        .saturating_mul(cols as u64)
        .saturating_mul(8)
        .saturating_mul(count as u64)
}

/// Refuse a dense allocation of `bytes` (described by `what`, e.g. "the 2N×2N stiffness
/// for N = 1000000") when it exceeds the available memory `available` (bytes; `None` =
/// unknown, then only sizes beyond the address space are refused). The error names
/// `field` (the setting that chooses the dense path, e.g. `method` or `model`; `memory`
/// where there is none), the size and the available memory, and suggests the large-N
/// method.
pub fn check_dense_with(
    field: &str,
    what: &str,
    bytes: u64,
    available: Option<u64>,
) -> Result<(), InputError> {
    let limit = available.unwrap_or(isize::MAX as u64);
    if bytes <= limit {
        return Ok(());
    }
    let avail = match available {
        Some(a) => format!("{} available", human_bytes(a)),
        None => "more than the address space".to_string(),
    };
    Err(InputError::invalid(
        field,
        format!(
            "{what} needs {} of dense storage, {avail}; use fewer cracks or, for a steady cycle or \
             λ2, the sparse large-N method (`method = large-n` of the cycle, `model = large-n` of the \
             shakedown bounds)",
            human_bytes(bytes)
        ),
    ))
}

/// [`check_dense_with`] against [`available_bytes`], naming the field
/// `memory`.
pub fn check_dense(what: &str, bytes: u64) -> Result<(), InputError> {
    check_dense_with("memory", what, bytes, available_bytes())
}

/// Buffers smaller than this are not worth a huge-page advice (fewer than four 2 MiB
/// pages; a 4 KiB-page TLB covers a few MiB anyway).
const HUGE_ADVICE_MIN_BYTES: usize = 8 << 20;

/// Ask the operating system to back the capacity of `v` (written or not) with
/// transparent huge pages where whole 2 MiB pages fit inside it. Call it right after
/// reserving, before the elements are written: pages already touched keep their size.
/// Advisory only: contents, length and capacity do not change, and where the system
/// does not support it (not Linux, transparent huge pages disabled, a buffer under
/// 8 MiB) nothing happens. Memory is not inflated: a huge page is only formed from
/// the buffer's own address range.
pub fn advise_huge_pages<T>(v: &mut Vec<T>) {
    let bytes = v.capacity().saturating_mul(std::mem::size_of::<T>());
    if bytes >= HUGE_ADVICE_MIN_BYTES {
        huge::advise(v.as_mut_ptr().cast::<u8>(), bytes);
    }
}

/// `vec![value; n]` in huge pages where the system allows ([`advise_huge_pages`] before
/// the elements are written): for large arrays read or written at random.
pub fn vec_in_huge_pages<T: Clone>(value: T, n: usize) -> Vec<T> {
    let mut v = Vec::with_capacity(n);
    advise_huge_pages(&mut v);
    v.resize(n, value);
    v
}

#[cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]
mod huge {
    use std::ffi::{c_int, c_void};

    unsafe extern "C" {
        /// The C library's `madvise(2)`.
        fn madvise(addr: *mut c_void, len: usize, advice: c_int) -> c_int;
    }

    /// `MADV_HUGEPAGE` of `<sys/mman.h>` on x86-64 and AArch64 Linux.
    const MADV_HUGEPAGE: c_int = 14;
    /// The transparent huge page size on x86-64 and AArch64 (4 KiB base pages).
    const HUGE: usize = 2 << 20;

    /// Advise the 2 MiB-aligned part of `[ptr, ptr + len)`.
    pub(super) fn advise(ptr: *mut u8, len: usize) {
        let lo = (ptr as usize).next_multiple_of(HUGE);
        let hi = (ptr as usize).saturating_add(len) / HUGE * HUGE;
        if hi > lo {
            // SAFETY: `[lo, hi)` lies inside one live allocation of the caller (a `Vec`'s
            // buffer) and is page-aligned. `MADV_HUGEPAGE` only sets the kernel's page-size
            // policy for the range: it neither frees, moves nor changes any byte, so no
            // Rust reference to the memory is affected. The result is ignored (advice).
            unsafe {
                madvise(lo as *mut c_void, hi - lo, MADV_HUGEPAGE);
            }
        }
    }
}

#[cfg(not(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64"))))]
mod huge {
    /// No page-size advice on this platform.
    pub(super) fn advise(_ptr: *mut u8, _len: usize) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_beyond_the_available_memory() {
        let b = dense_matrix_bytes(2_000_000, 2_000_000, 1);
        assert_eq!(b, 32_000_000_000_000);
        let e = check_dense_with("memory", "the stiffness", b, Some(8 << 30))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("invalid memory") && e.contains("32000.0 GB") && e.contains("8.6 GB available"),
            "{e}"
        );
        assert!(e.contains("large-n"), "{e}");
        assert!(check_dense_with("memory", "x", 1 << 20, Some(8 << 30)).is_ok());
        assert!(check_dense_with("memory", "x", u64::MAX, None).is_err());
        assert_eq!(dense_matrix_bytes(usize::MAX, usize::MAX, 3), u64::MAX);
    }

    #[test]
    fn huge_page_advice_keeps_the_contents() {
        // Advice on a partly written buffer: what was written stays, the rest can be
        // written after it; a small buffer is left alone.
        let mut v: Vec<u64> = Vec::with_capacity(3 << 20);
        v.extend(0..1000);
        advise_huge_pages(&mut v);
        v.extend(1000..(3 << 20));
        assert!(v.iter().enumerate().all(|(k, &x)| x == k as u64));
        let mut small = vec![7u8; 100];
        advise_huge_pages(&mut small);
        assert_eq!(small, vec![7u8; 100]);
        assert_eq!(vec_in_huge_pages(3u32, 5 << 20), vec![3u32; 5 << 20]);
        assert!(vec_in_huge_pages(0u8, 0).is_empty());
    }
}

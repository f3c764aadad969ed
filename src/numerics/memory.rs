//! The memory check before a dense allocation.
//!
//! A dense `2N × 2N` stiffness takes `32 N²` bytes; at `N = 10⁶` that is 32 TB and the
//! allocator aborts the process. [`check_dense`] compares the bytes a dense path needs
//! with [`available_bytes`] before allocating and refuses with an
//! [`InputError`] naming the size. Cost: one read of `/proc/meminfo`.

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
}

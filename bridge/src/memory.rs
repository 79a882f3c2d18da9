//! The process's resident memory, for the report's memory figures and the run summary (Linux:
//! `/proc/self/status`; elsewhere every figure is `None`).
//!
//! The peak of one run inside a longer process (the report runs every case in one) is measured by
//! resetting the kernel's high-water mark before the run (`/proc/self/clear_refs`, value 5, Linux
//! 4.0 and later) and reading `VmHWM` after it. Bytes per material point are the peak less the
//! resident memory before the run (the executable, the allocator's pool), over the points.

/// A field of `/proc/self/status` in bytes (`VmRSS`, `VmHWM`: given there in kB).
fn status_bytes(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with(field) && l[field.len()..].starts_with(':'))?;
    let kb: u64 = line[field.len() + 1..].trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kb * 1024)
}

/// The resident memory now \[bytes\].
pub fn resident() -> Option<u64> {
    status_bytes("VmRSS")
}

/// The peak resident memory since the process started or since [`reset_peak`] \[bytes\].
pub fn peak() -> Option<u64> {
    status_bytes("VmHWM")
}

/// Return the allocator's free memory to the system (glibc keeps what an earlier run freed, and
/// the next run would reuse it without raising the peak), then reset the peak to the resident
/// memory now; false where the kernel does not allow it (then [`peak`] is the process's peak).
pub fn reset_peak() -> bool {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        extern "C" {
            fn malloc_trim(pad: usize) -> i32;
        }
        // SAFETY: malloc_trim only releases free heap pages; it has no preconditions.
        unsafe {
            malloc_trim(0);
        }
    }
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The memory of a run that started at `before` resident bytes and peaked at `peak`, over `points`
/// material points \[bytes per point\]; `None` without figures or points.
pub fn per_point(before: Option<u64>, peak: Option<u64>, points: usize) -> Option<f64> {
    match (before, peak) {
        (Some(b), Some(p)) if points > 0 => Some(p.saturating_sub(b) as f64 / points as f64),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_large_allocation_raises_the_peak_by_its_size() {
        let (Some(before), true) = (resident(), reset_peak()) else {
            return; // not Linux, or the kernel refuses the reset
        };
        let n = 64 << 20;
        // Touch every page (an untouched allocation is not resident).
        let mut v = vec![0u8; n];
        for i in (0..n).step_by(4096) {
            v[i] = 1;
        }
        std::hint::black_box(&v);
        let peak = peak().unwrap();
        assert!(peak >= before + (n as u64) * 9 / 10, "peak {peak} before {before}");
        assert!(per_point(Some(before), Some(peak), n).unwrap() >= 0.9);
        drop(v);
        assert_eq!(per_point(None, Some(1), 1), None);
    }
}

//! Measurements of the machine and of this process, from `/proc` (Linux; `None` or
//! "unknown" elsewhere): peak resident memory, CPU time, the CPU model and load.
//!
//! Peak memory per case: a benchmark that runs several cases in one process resets the
//! kernel's peak (VmHWM) to the current resident size before each case (`5` written to
//! `/proc/self/clear_refs`, Linux ≥ 4.0) and reads VmHWM after it ([`CasePeak`]), so each
//! case reports its own peak (which includes what the process already held at its
//! start, reported beside it). Where the reset is refused, the figure is the process
//! peak so far, and `peak_scope` says so.

use serde_json::{Value, json};
use std::time::Instant;

fn proc_field(file: &str, key: &str) -> Option<u64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Peak resident set size (VmHWM), bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    proc_field("/proc/self/status", "VmHWM:").map(|kb| kb * 1024)
}

/// Current resident set size (VmRSS), bytes.
pub fn rss_bytes() -> Option<u64> {
    proc_field("/proc/self/status", "VmRSS:").map(|kb| kb * 1024)
}

/// Reset VmHWM to the current resident size; false where the system refuses.
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The peak memory of one case of a benchmark, and of the whole process across cases.
pub struct CasePeak {
    reset: bool,
    rss_at_start: Option<u64>,
}

/// The largest VmHWM seen before any reset: the process peak once the cases reset it.
static PROCESS_PEAK: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn note_process_peak() {
    if let Some(b) = peak_rss_bytes() {
        PROCESS_PEAK.fetch_max(b, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Peak resident memory of the whole process so far, bytes: the largest VmHWM seen
/// across the per-case resets.
pub fn process_peak_rss_bytes() -> Option<u64> {
    note_process_peak();
    match PROCESS_PEAK.load(std::sync::atomic::Ordering::Relaxed) {
        0 => None,
        b => Some(b),
    }
}

impl CasePeak {
    /// Start a case: remember the process peak so far, reset VmHWM.
    pub fn start() -> Self {
        note_process_peak();
        let reset = reset_peak_rss();
        CasePeak {
            reset,
            rss_at_start: rss_bytes(),
        }
    }

    /// The case's peak resident size so far, bytes.
    pub fn peak_bytes(&self) -> Option<u64> {
        note_process_peak();
        peak_rss_bytes()
    }

    /// `{"peak_rss_bytes", "rss_at_start_bytes", "peak_scope"}` of the case so far.
    pub fn json(&self) -> Value {
        json!({
            "peak_rss_bytes": self.peak_bytes(),
            "rss_at_start_bytes": self.rss_at_start,
            "peak_scope": if self.reset { "case" } else { "process" },
        })
    }
}

/// User + system CPU time of this process, seconds (from /proc/self/stat, 100 ticks/s).
pub fn cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = &text[text.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ut: f64 = f.get(11)?.parse().ok()?;
    let st: f64 = f.get(12)?.parse().ok()?;
    Some((ut + st) / 100.0)
}

/// The machine a benchmark ran on: CPU model, cores, rayon threads, load average and
/// available memory.
pub fn machine() -> Value {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|s| s.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default();
    json!({
        "cpu": cpu,
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "rayon_threads": rayon::current_num_threads(),
        "load_average": load,
        "mem_available_bytes": crackdamp::solver::auto::available_bytes(),
        "allocator": "system (the crackdamp command uses mimalloc)",
    })
}

/// A timer of wall and CPU time.
pub struct Clock {
    wall: Instant,
    cpu: f64,
}

impl Clock {
    /// Start both clocks.
    pub fn start() -> Self {
        Clock {
            wall: Instant::now(),
            cpu: cpu_seconds().unwrap_or(0.0),
        }
    }

    /// `(wall, cpu)` seconds since [`Clock::start`].
    pub fn read(&self) -> (f64, f64) {
        (
            self.wall.elapsed().as_secs_f64(),
            cpu_seconds().unwrap_or(0.0) - self.cpu,
        )
    }
}

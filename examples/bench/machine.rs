//! Measurements of the machine and of this process, from `/proc` (Linux; `None` or
//! "unknown" elsewhere): peak resident memory, CPU time, the CPU model and load.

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

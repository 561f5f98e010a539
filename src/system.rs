//! What the machine can give a run: memory, checked before large allocations so that an input
//! too large for this machine is refused with the numbers instead of aborting the process.

use crate::error::{Error, Result};
use std::path::Path;

/// Memory the kernel says it can give without swapping (`MemAvailable` in /proc/meminfo), in
/// bytes; None where that is not known (the check is then skipped).
pub fn available_memory_bytes() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Refuses `bytes` of working memory for `what` when the machine has less available.
pub fn check_memory(file: &Path, what: &str, bytes: u64) -> Result<()> {
    let Some(available) = available_memory_bytes() else {
        return Ok(());
    };
    if bytes > available {
        return Err(Error::input(
            file,
            what,
            format!(
                "it needs about {:.1} GB of memory and this machine has {:.1} GB available",
                bytes as f64 / 1e9,
                available as f64 / 1e9
            ),
            "make it smaller (fewer pixels), or run on a machine with more memory",
        ));
    }
    Ok(())
}

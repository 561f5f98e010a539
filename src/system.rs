//! What the machine can give a run: memory, checked before large allocations so that an input
//! too large for this machine is refused with the numbers instead of aborting the process; and
//! large pages for the arrays that traversal reads at random; and prefetch hints for them.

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

/// Collects `items` into a vector whose memory the kernel is asked to back with 2 MiB pages
/// (Linux transparent huge pages; in the kernel's default `madvise` mode only memory so marked
/// gets them). A search through a large mesh reads nodes and triangles scattered over tens of
/// megabytes, and with 4 KiB pages nearly every read below the top of the tree also misses the
/// TLB (Zen 3's 2,048 second-level entries cover 8 MiB; with 2 MiB pages they cover 4 GiB).
/// Embree offers the same (its `hugepages` device option). Elsewhere, or where the kernel
/// declines, the vector is an ordinary one.
pub fn collect_on_huge_pages<T>(items: impl ExactSizeIterator<Item = T>) -> Vec<T> {
    let mut collected: Vec<T> = Vec::with_capacity(items.len());
    let bytes = collected.capacity() * std::mem::size_of::<T>();
    // Pages not yet touched are then faulted in 2 MiB at a time as they are written.
    advise_huge_pages(collected.as_ptr() as usize, bytes, HugePageAdvice::Mark);
    collected.extend(items);
    // The allocator may have handed out memory that a freed array had touched, whose 4 KiB
    // pages the mark leaves as they are: the kernel copies those into huge pages now.
    advise_huge_pages(collected.as_ptr() as usize, bytes, HugePageAdvice::Collapse);
    collected
}

#[derive(Clone, Copy)]
enum HugePageAdvice {
    /// `MADV_HUGEPAGE`: back this memory with huge pages where the kernel can.
    Mark,
    /// `MADV_COLLAPSE` (Linux 6.1): turn the 4 KiB pages already there into huge pages, now.
    Collapse,
}

/// Gives the advice for the 2 MiB-aligned part of the `bytes` at `start`. A kernel without
/// transparent huge pages (or older than the advice) refuses it, and the pages stay 4 KiB:
/// nothing to report.
fn advise_huge_pages(start: usize, bytes: usize, advice: HugePageAdvice) {
    #[cfg(target_os = "linux")]
    {
        const HUGE_PAGE_BYTES: usize = 2 << 20;
        // The kernel's ABI value (include/uapi/asm-generic/mman-common.h); the libc crate
        // defines it for glibc targets only.
        const MADV_COLLAPSE: libc::c_int = 25;
        let first = start.next_multiple_of(HUGE_PAGE_BYTES);
        let last = (start + bytes) / HUGE_PAGE_BYTES * HUGE_PAGE_BYTES;
        if last > first {
            let advice = match advice {
                HugePageAdvice::Mark => libc::MADV_HUGEPAGE,
                HugePageAdvice::Collapse => MADV_COLLAPSE,
            };
            // SAFETY: the range lies inside an allocation the caller owns; the advice only
            // changes how the kernel backs those pages, never what they hold.
            unsafe {
                libc::madvise(first as *mut libc::c_void, last - first, advice);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = (start, bytes, advice);
}

/// Asks for the cache lines that `value` spans, ahead of reading it (a no-op off x86-64).
#[inline(always)]
pub fn prefetch<T>(value: &T) {
    let start = (value as *const T).cast::<u8>();
    // From the line that holds the first byte to the one that holds the last.
    let offset = start as usize % 64;
    let lines = (offset + std::mem::size_of::<T>()).div_ceil(64);
    prefetch_lines(start.wrapping_sub(offset), lines);
}

/// Asks for `lines` consecutive cache lines from address `p`.
#[inline(always)]
pub fn prefetch_lines(p: *const u8, lines: usize) {
    for line in 0..lines {
        prefetch_line(p.wrapping_add(64 * line));
    }
}

/// Asks for the cache line that holds address `p` (a no-op off x86-64). `p` need not point
/// into an allocation: a prefetch is a hint that never faults.
#[inline(always)]
fn prefetch_line(p: *const u8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: prefetching never faults, whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast())
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn collected_items_are_the_items() {
        let items: Vec<u64> = (0..3_000_000).map(|i| i * 7 + 1).collect();
        assert_eq!(collect_on_huge_pages(items.iter().copied()), items);
        let empty: Vec<u8> = collect_on_huge_pages(std::iter::empty());
        assert!(empty.is_empty());
    }

    /// The kernel records the advice as the `hg` flag of the memory area that holds the
    /// vector (`/proc/self/smaps`, proc(5)), whichever transparent-huge-page mode it runs in.
    #[cfg(target_os = "linux")]
    #[test]
    fn a_large_vector_is_marked_for_huge_pages() {
        let marked = |address: usize| -> bool {
            let smaps = std::fs::read_to_string("/proc/self/smaps").unwrap();
            let mut inside = false;
            for line in smaps.lines() {
                let range = line.split_whitespace().next().unwrap_or("");
                if let Some((a, b)) = range.split_once('-')
                    && let (Ok(a), Ok(b)) =
                        (usize::from_str_radix(a, 16), usize::from_str_radix(b, 16))
                {
                    inside = (a..b).contains(&address);
                } else if inside && let Some(flags) = line.strip_prefix("VmFlags:") {
                    return flags.split_whitespace().any(|f| f == "hg");
                }
            }
            panic!("address {address:#x} is in no memory area of /proc/self/smaps")
        };
        // 16 MiB: at least seven whole 2 MiB pages wherever the allocator puts it.
        let advised = collect_on_huge_pages(std::iter::repeat_n(1u8, 16 << 20));
        let middle = advised.as_ptr() as usize + advised.len() / 2;
        assert!(
            marked(middle),
            "the advised vector's memory lacks the hg flag"
        );
        let plain = vec![1u8; 16 << 20];
        let middle = plain.as_ptr() as usize + plain.len() / 2;
        assert!(
            !marked(middle),
            "an ordinary vector has the hg flag: the test sees nothing"
        );
    }
}

//! The memory mimalloc hands out, faulted in ahead of use by a second thread.
//!
//! A page of memory the process has never touched costs a fault when it is first written: the
//! kernel clears it, and on a virtual machine the host must first back it. On this machine that
//! is as much as 1.3 to 1.8 s a GB of fresh memory, as long as the 10⁶-volume chain's whole `check`
//! spends in its own work (`docs/performance.md`, "Session 33"). A machine of more than one
//! core has one to spare while the compiler runs on another, so a helper thread asks the kernel
//! to fault in the pages the compiler is about to write (`madvise(MADV_POPULATE_WRITE)`: the
//! pages are made present and writable as a write would make them, and nothing is written), and
//! the compiler finds them ready. The JVM's `AlwaysPreTouch` faults in a whole heap at start;
//! here only a little ahead of each place the compiler writes, so that the peak resident memory
//! grows by little; and only once the process has grown to [`ACTIVATE_AT`], so that a small
//! command's memory is as it was.
//!
//! How the allocator's memory is known: before `main` (a function of the executable's
//! `.init_array`, which runs before Rust's runtime makes its first allocation), the binary maps a
//! region of address space of its own, reserved and not backed, and gives it to mimalloc as its
//! first arena, with a commit callback (`mi_manage_memory`, mimalloc 3). mimalloc takes its
//! memory from its first arena first, and calls the callback for each range it starts to use
//! and each it gives back. The region is seen as chunks of 2 MiB, one transparent huge page
//! each: the callback marks the chunks in use; the helper looks at which of them are resident
//! (`mincore`), and faults in the next [`LEAD`] chunks in use past each chunk the compiler has
//! touched itself (a resident chunk the helper did not fault in), that is past every place where
//! the compiler is filling memory: a long vector, the nodes of a tree, a table. It cannot see
//! the compiler reach the chunks it faulted in, so the compiler faults one chunk in every
//! `LEAD + 1` of a long run itself, and at most `LEAD` chunks past the end of what the compiler
//! fills are faulted in for nothing (a vector's capacity past its length). Past the region's
//! end mimalloc reserves arenas of its own, as it would have from the start.
//!
//! The same function sets how long mimalloc keeps freed memory before it gives it back to the
//! system ([`PURGE_DELAY_MS`], 10 ms against mimalloc's own second, unless
//! `MIMALLOC_PURGE_DELAY` is set): a check's phases free much of what the one before made (the
//! syntax tree, flattening's scratch), and a second's worth of it stayed resident at the peak.
//! A run's steps, which free and make the same buffers again and again, have mimalloc's own
//! delay back ([`running`]).
//!
//! `MULTIPOLE_PRETOUCH=0` leaves mimalloc as it is, with no region, no helper and its own purge
//! delay.
//!
//! This module's `unsafe` (the crate denies `unsafe_code`; this module allows it) keeps these
//! invariants:
//! - the region is mapped once, readable and writable, and never unmapped: the arena owns it for
//!   the process's life;
//! - the helper never reads or writes the region: `mincore` and `MADV_POPULATE_WRITE` leave
//!   every byte as it is, so both are sound while the allocator and the program use the pages;
//! - the commit callback runs inside mimalloc's allocation path, so it never allocates: it sets
//!   atomic bits and unparks the helper; a decommit (mimalloc's purge of memory it no longer
//!   uses) gives the pages back with `MADV_DONTNEED`, after which they read as zero, which
//!   mimalloc does not assume (it tracks which of the arena's slices were ever used);
//! - the function run before `main` only reads the environment, maps memory and calls mimalloc:
//!   it uses nothing of Rust's runtime, does not allocate, and cannot panic.

#![allow(unsafe_code)]

use std::ffi::c_void;
use std::ptr::null_mut;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::thread::Thread;
use std::time::Duration;

/// The address space reserved for the arena (an arena of 16 GiB, mimalloc's largest, needs more
/// room for its bitmaps than mimalloc allows one). Only what is used is ever backed.
const REGION: usize = 8 << 30;

/// A chunk of the region: one transparent huge page, and the step of each request to the
/// kernel.
const CHUNK: usize = 2 << 20;

/// The region's chunks.
const CHUNKS: usize = REGION / CHUNK;

/// How many chunks in use the helper faults in past each one the compiler touched itself.
const LEAD: usize = 1;

/// The resident memory from which the helper starts: below it, fresh memory costs a command
/// little, and what the helper faults in ahead would be a large part of a small command's
/// memory.
const ACTIVATE_AT: usize = 64 << 20;

/// How often the helper looks at the resident memory until then, and, once started and idle,
/// at the chunks: first after [`POLL`], then twice as long after each look that found nothing
/// to do, up to [`POLL_MAX`], so that a long run with little new memory is not woken a thousand
/// times a second.
const POLL: Duration = Duration::from_millis(1);
const POLL_MAX: Duration = Duration::from_millis(64);

/// The region's first chunk (aligned to a huge page); zero when the arena could not be made.
static BASE: AtomicUsize = AtomicUsize::new(0);
/// The first chunk past the arena's bitmaps, which it keeps at the region's start and touches
/// sparsely: the helper leaves them alone.
static FIRST: AtomicUsize = AtomicUsize::new(0);
/// One past the highest chunk the arena has used.
static USED: AtomicUsize = AtomicUsize::new(0);
/// The chunks the arena uses (a bit each, set by a commit, cleared by a decommit that covers
/// the chunk), and those the helper has faulted in since.
static IN_USE: [AtomicU64; CHUNKS / 64] = [const { AtomicU64::new(0) }; CHUNKS / 64];
static FAULTED: [AtomicU64; CHUNKS / 64] = [const { AtomicU64::new(0) }; CHUNKS / 64];
/// What the helper has faulted in, in bytes.
static FAULTED_BYTES: AtomicUsize = AtomicUsize::new(0);

/// The helper thread, unparked when the arena starts to use memory.
static HELPER: OnceLock<Thread> = OnceLock::new();

/// How long mimalloc keeps memory freed before it gives it back to the system, in
/// milliseconds, where `MIMALLOC_PURGE_DELAY` does not say: its own 1,000 kept a second's worth
/// of freed memory resident, the 10⁶ mesh's syntax tree and flattening's scratch among it, so
/// that its peak came to 1,737 MB, against 1,506 MB with 10 (`docs/performance.md`, Session
/// 38).
const PURGE_DELAY_MS: std::ffi::c_long = 10;

/// mimalloc 3's own purge delay, in milliseconds, given back for a run's steps ([`running`]).
const MIMALLOC_PURGE_DELAY_MS: std::ffi::c_long = 1000;

/// `mi_option_purge_delay` in mimalloc 3's `mi_option_t` (`mimalloc.h`; the `-sys` crate
/// names no constant for it).
const MI_OPTION_PURGE_DELAY: std::ffi::c_int = 15;

unsafe extern "C" {
    /// Sets one of mimalloc's options (`mimalloc.h`).
    fn mi_option_set(option: std::ffi::c_int, value: std::ffi::c_long);

    /// mimalloc 3's arena over memory of the caller's, with a callback for its commits
    /// (`mimalloc.h`; not among the `-sys` crate's declarations).
    fn mi_manage_memory(
        start: *mut c_void,
        size: usize,
        is_committed: bool,
        is_pinned: bool,
        is_zero: bool,
        numa_node: i32,
        exclusive: bool,
        commit_fun: Option<CommitFun>,
        commit_fun_arg: *mut c_void,
        arena_id: *mut *mut c_void,
    ) -> bool;
}

/// `mi_commit_fun_t`: commit (or decommit) `size` bytes at `start`.
type CommitFun = unsafe extern "C" fn(
    commit: bool,
    start: *mut c_void,
    size: usize,
    is_zero: *mut bool,
    arg: *mut c_void,
) -> bool;

fn set(bits: &[AtomicU64], chunk: usize) {
    bits[chunk / 64].fetch_or(1 << (chunk % 64), Ordering::AcqRel);
}

fn clear(bits: &[AtomicU64], chunk: usize) {
    bits[chunk / 64].fetch_and(!(1 << (chunk % 64)), Ordering::AcqRel);
}

fn get(bits: &[AtomicU64], chunk: usize) -> bool {
    bits[chunk / 64].load(Ordering::Acquire) & (1 << (chunk % 64)) != 0
}

/// The arena's commit callback (see the module's invariants: it must not allocate).
unsafe extern "C" fn commit(
    commit: bool,
    start: *mut c_void,
    size: usize,
    _is_zero: *mut bool,
    _arg: *mut c_void,
) -> bool {
    let base = BASE.load(Ordering::Acquire);
    let (start, end) = (start as usize, start as usize + size);
    if commit {
        // The region is readable and writable already; mark the chunks the arena now uses.
        if base != 0 && size > 0 {
            let (first, last) = ((start - base) / CHUNK, (end - 1 - base) / CHUNK);
            for chunk in first..=last.min(CHUNKS - 1) {
                set(&IN_USE, chunk);
            }
            USED.fetch_max(last + 1, Ordering::AcqRel);
            if let Some(helper) = HELPER.get() {
                helper.unpark();
            }
        }
        true
    } else {
        // The chunks wholly given back are no longer in use, nor faulted in.
        if base != 0 {
            let first = (start - base).div_ceil(CHUNK);
            let past = (end - base) / CHUNK;
            for chunk in first..past.min(CHUNKS) {
                clear(&IN_USE, chunk);
                clear(&FAULTED, chunk);
            }
        }
        // SAFETY: a range of the region that the arena no longer uses; its pages read as zero
        // afterwards, which mimalloc does not assume of memory it has used.
        unsafe { libc::madvise(start as *mut c_void, size, libc::MADV_DONTNEED) == 0 }
    }
}

/// Whether the purge delay is the environment's, which is left as it is.
fn purge_delay_given() -> bool {
    // SAFETY: a NUL-terminated name; the environment is not changed while this reads it.
    unsafe { !libc::getenv(c"MIMALLOC_PURGE_DELAY".as_ptr()).is_null() }
}

/// Tells the allocator that the compiler's phases are over and a run's steps begin: they free
/// and make the same buffers again and again, and giving them back after 10 ms cost the 10⁵
/// chain's run 0.3 s of system time (faulting them in again); freed memory is kept for
/// mimalloc's own second from here.
pub fn running() {
    if BASE.load(Ordering::Acquire) == 0 || purge_delay_given() {
        return;
    }
    // SAFETY: mimalloc's options may be set at any time.
    unsafe { mi_option_set(MI_OPTION_PURGE_DELAY, MIMALLOC_PURGE_DELAY_MS) };
}

/// Registered to run before `main`, before Rust's runtime first allocates.
#[used]
#[unsafe(link_section = ".init_array")]
static BEFORE_MAIN: extern "C" fn() = arena;

/// Maps the region and makes it mimalloc's first arena; leaves [`BASE`] zero when either
/// fails, or when `MULTIPOLE_PRETOUCH=0` (mimalloc then reserves its arenas itself, as without
/// this module).
extern "C" fn arena() {
    if off() {
        return;
    }
    if !purge_delay_given() {
        // SAFETY: mimalloc's options may be set at any time.
        unsafe { mi_option_set(MI_OPTION_PURGE_DELAY, PURGE_DELAY_MS) };
    }
    // Room to align the region to a chunk.
    let len = REGION + CHUNK;
    // SAFETY: a fresh anonymous private mapping; nothing else refers to it.
    let raw = unsafe {
        libc::mmap(
            null_mut(),
            len,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS | libc::MAP_NORESERVE,
            -1,
            0,
        )
    };
    if raw == libc::MAP_FAILED {
        return;
    }
    let base = (raw as usize).next_multiple_of(CHUNK);
    BASE.store(base, Ordering::Release);
    let mut id = null_mut();
    // SAFETY: the region is mapped, aligned and unused, and the arena owns it from here on; it is
    // not committed (mimalloc asks through the callback, which keeps the module's invariants)
    // and reads as zero.
    let managed = unsafe {
        mi_manage_memory(
            base as *mut c_void,
            REGION,
            false,
            false,
            true,
            -1,
            false,
            Some(commit),
            null_mut(),
            &mut id,
        )
    };
    if !managed {
        BASE.store(0, Ordering::Release);
        return;
    }
    // The arena's first commit was its own bitmaps. Transparent huge pages for the data only: a
    // huge page is backed whole when any byte of it is touched.
    let first = USED.load(Ordering::Acquire);
    FIRST.store(first, Ordering::Release);
    let data = base + first * CHUNK;
    // SAFETY: a range inside the region. Huge pages are advice: refused, the pages are small.
    unsafe {
        libc::madvise(
            data as *mut c_void,
            base + REGION - data,
            libc::MADV_HUGEPAGE,
        )
    };
}

/// Whether `MULTIPOLE_PRETOUCH=0` turns the helper off (read with the C library, which does not
/// allocate, since this runs before `main`).
fn off() -> bool {
    // SAFETY: a NUL-terminated name; the value, if any, is a NUL-terminated string that lives
    // while the environment is not changed, which nothing does before `main`.
    unsafe {
        let value = libc::getenv(c"MULTIPOLE_PRETOUCH".as_ptr());
        !value.is_null() && std::ffi::CStr::from_ptr(value).to_bytes() == b"0"
    }
}

/// The process's resident memory, from `/proc/self/statm` (zero where it cannot be read).
fn resident() -> usize {
    let Ok(statm) = std::fs::read_to_string("/proc/self/statm") else {
        return 0;
    };
    let pages = statm
        .split_ascii_whitespace()
        .nth(1)
        .and_then(|p| p.parse::<usize>().ok());
    pages.unwrap_or(0) * page_size()
}

/// The system's page size (4096 where it cannot be had).
fn page_size() -> usize {
    // SAFETY: sysconf has no preconditions.
    usize::try_from(unsafe { libc::sysconf(libc::_SC_PAGESIZE) }).unwrap_or(4096)
}

/// Starts the helper, once, if the arena was made.
pub fn pretouch() {
    if BASE.load(Ordering::Acquire) == 0 || HELPER.get().is_some() {
        return;
    }
    let spawned = std::thread::Builder::new()
        .name("pretouch".into())
        .stack_size(64 << 10)
        .spawn(helper);
    if let Ok(handle) = spawned {
        let _ = HELPER.set(handle.thread().clone());
    }
}

/// The helper: from when the process has grown to [`ACTIVATE_AT`], looks at the chunks in use
/// and faults in those ahead of the compiler, for the process's life, or until the kernel
/// refuses.
fn helper() {
    let mut wait = POLL;
    while resident() < ACTIVATE_AT {
        std::thread::sleep(wait);
        wait = (wait * 2).min(POLL_MAX);
    }
    let base = BASE.load(Ordering::Acquire);
    let first = FIRST.load(Ordering::Acquire);
    let page = page_size();
    let mut residency: Vec<u8> = Vec::new();
    let mut wait = POLL;
    loop {
        match look(base, first, page, &mut residency) {
            None => return,
            Some(0) => {
                std::thread::park_timeout(wait);
                wait = (wait * 2).min(POLL_MAX);
            }
            Some(_) => wait = POLL,
        }
    }
}

/// One look at the chunks in use: faults in the [`LEAD`] chunks in use past each the compiler
/// touched itself, and answers how many it faulted in (`None` when the kernel refuses, as one
/// before Linux 5.14 that has no `MADV_POPULATE_WRITE` does: the compiler then faults its pages
/// in itself, as without a helper).
fn look(base: usize, first: usize, page: usize, residency: &mut Vec<u8>) -> Option<usize> {
    let used = USED.load(Ordering::Acquire).min(CHUNKS);
    if used <= first {
        return Some(0);
    }
    let start = base + first * CHUNK;
    let len = (used - first) * CHUNK;
    residency.resize(len / page, 0);
    // SAFETY: a range inside the region, which stays mapped; mincore writes one byte a page into
    // a vector of that many.
    if unsafe { libc::mincore(start as *mut c_void, len, residency.as_mut_ptr()) } != 0 {
        return Some(0);
    }
    let per_chunk = CHUNK / page;
    let mut faulted = 0;
    // How many more chunks in use past the last one the compiler touched to fault in.
    let mut lead = 0usize;
    for chunk in first..used {
        let at = (chunk - first) * per_chunk;
        let resident = residency[at..at + per_chunk].iter().any(|r| r & 1 == 1);
        if get(&FAULTED, chunk) {
            lead = lead.saturating_sub(1);
        } else if resident {
            lead = LEAD;
        } else if lead > 0 && get(&IN_USE, chunk) {
            let address = base + chunk * CHUNK;
            // SAFETY: a chunk inside the region, which stays mapped; populating writes nothing.
            let rc =
                unsafe { libc::madvise(address as *mut c_void, CHUNK, libc::MADV_POPULATE_WRITE) };
            if rc != 0 {
                return None;
            }
            set(&FAULTED, chunk);
            FAULTED_BYTES.fetch_add(CHUNK, Ordering::Relaxed);
            faulted += 1;
            lead -= 1;
        } else {
            lead = 0;
        }
    }
    Some(faulted)
}

/// How much of the region the arena has come to use and how much the helper has faulted in, in
/// bytes; `None` when the arena could not be made.
pub fn progress() -> Option<(usize, usize)> {
    (BASE.load(Ordering::Acquire) != 0).then(|| {
        let used = USED.load(Ordering::Acquire);
        let first = FIRST.load(Ordering::Acquire);
        (
            used.saturating_sub(first) * CHUNK,
            FAULTED_BYTES.load(Ordering::Relaxed),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether the page at `at` is resident.
    fn resident_at(at: usize) -> bool {
        let mut r = 0u8;
        // SAFETY: one page of the region, which stays mapped; mincore writes one byte.
        let rc = unsafe { libc::mincore((at & !(page_size() - 1)) as *mut c_void, 1, &mut r) };
        rc == 0 && r & 1 == 1
    }

    /// Whether this kernel has `MADV_POPULATE_WRITE` (Linux 5.14 and later): without it the
    /// helper stops at its first request, and the command faults its pages in itself.
    fn populates() -> bool {
        // SAFETY: a fresh private mapping of one page, populated and unmapped here.
        unsafe {
            let p = libc::mmap(
                null_mut(),
                4096,
                libc::PROT_READ | libc::PROT_WRITE,
                libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
                -1,
                0,
            );
            if p == libc::MAP_FAILED {
                return false;
            }
            let ok = libc::madvise(p, 4096, libc::MADV_POPULATE_WRITE) == 0;
            libc::munmap(p, 4096);
            if !ok {
                eprintln!("this kernel has no MADV_POPULATE_WRITE: nothing is faulted in ahead");
            }
            ok
        }
    }

    /// The function before `main` ran before the first allocation, and mimalloc made the region
    /// its first arena: small and large blocks both come from it.
    #[test]
    fn the_allocator_takes_its_memory_from_the_region() {
        if off() {
            return;
        }
        let base = BASE.load(Ordering::Acquire);
        assert_ne!(base, 0, "the region was made an arena");
        let small = Box::new(7u64);
        let large = vec![1u8; 8 << 20];
        for p in [&raw const *small as usize, large.as_ptr() as usize] {
            assert!(
                (base..base + REGION).contains(&p),
                "{p:#x} not in {base:#x}"
            );
        }
        assert!(progress().is_some_and(|(used, _)| used > 8 << 20));
    }

    /// Past a chunk the program touched itself, the helper faults in the next chunk in use, and
    /// not the one after it (a vector's capacity past what is written stays untouched).
    #[test]
    fn the_chunk_after_one_touched_is_faulted_in_and_no_more() {
        if off() || !populates() {
            return;
        }
        // Grow the process past where the helper starts.
        let mut ballast = vec![0u8; ACTIVATE_AT + (16 << 20)];
        for i in (0..ballast.len()).step_by(4096) {
            ballast[i] = 1;
        }
        pretouch();
        let mut v: Vec<u8> = Vec::with_capacity(64 << 20);
        // A chunk well inside the vector's memory (the allocator writes at its start, and the
        // helper may fault in the chunk after that), with the one before it and five after it
        // neither resident (no page of them) nor faulted in: the vector's memory may have been
        // another test's, written and freed, and a resident page in the chunk before would let
        // the helper fault this one in ahead of the write, and then not the next.
        let base = BASE.load(Ordering::Acquire);
        let page = page_size();
        let clean = |at: usize| {
            !get(&FAULTED, (at - base) / CHUNK)
                && (0..CHUNK).step_by(page).all(|p| !resident_at(at + p))
        };
        let first = (v.as_ptr() as usize).next_multiple_of(CHUNK) + 8 * CHUNK;
        let touched = (0..20)
            .map(|k| first + k * CHUNK)
            .find(|&at| (0..7).all(|k| clean(at - CHUNK + k * CHUNK)))
            .expect("seven chunks of fresh memory in the vector");
        let offset = touched - v.as_ptr() as usize;
        v.spare_capacity_mut()[offset].write(1);
        let next = touched + CHUNK;
        let deadline = std::time::Instant::now() + Duration::from_secs(20);
        while !resident_at(next) && std::time::Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(
            resident_at(next),
            "the chunk after the one written was faulted in"
        );
        // Several more looks of the helper: the chunk after that stays as it was.
        std::thread::sleep(Duration::from_millis(300));
        assert!(!resident_at(next + CHUNK), "and not the chunk after it");
        assert!(!resident_at(next + 4 * CHUNK));
        std::hint::black_box((&ballast, &v));
    }
}

//! Stepping first. On a machine with as many busy workers as cores, every
//! other thread of the process — HTTP, Zenoh, the store's writer and
//! SQLite — competes with the workers for the same cores, and the kernel's
//! fair scheduler hands it whole time slices: a worker preempted for a few
//! milliseconds leaves its twins that far behind the wall clock. So once the
//! workers run, every other thread but SQLite's is moved to a lower
//! priority (nice [`BACKGROUND_NICE`]); threads they start later inherit it. Raising a
//! nice value needs no privilege. Under full load the background threads
//! still get about a tenth of a core each (the weight of nice 10 against
//! nice 0), which the writer and the REST API need a fraction of.

/// The nice value of every thread but the workers.
pub const BACKGROUND_NICE: i32 = 10;

/// Threads that keep their priority besides the workers: SQLite's
/// connection threads, where the store's commits run — durability (a
/// crash loses at most the last second of samples) before REST latency.
pub const KEEP_SQLITE: &str = "sqlx-sqlite";

/// Moves every thread of the process whose name starts with none of
/// `keep_prefixes` to [`BACKGROUND_NICE`]. Returns how many were moved
/// (0 where per-thread priorities are not available).
#[cfg(target_os = "linux")]
pub fn lower_all_but(keep_prefixes: &[&str]) -> usize {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return 0;
    };
    let mut moved = 0;
    for task in tasks.flatten() {
        let Some(tid) = task
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<libc::id_t>().ok())
        else {
            continue;
        };
        let name = std::fs::read_to_string(task.path().join("comm")).unwrap_or_default();
        if keep_prefixes.iter().any(|p| name.trim_end().starts_with(p)) {
            continue;
        }
        // SAFETY: setpriority takes plain integers; on Linux PRIO_PROCESS
        // with a thread id sets that thread's nice value.
        let rc = unsafe { libc::setpriority(libc::PRIO_PROCESS, tid, BACKGROUND_NICE) };
        if rc == 0 {
            moved += 1;
        }
    }
    moved
}

#[cfg(not(target_os = "linux"))]
pub fn lower_all_but(_keep_prefixes: &[&str]) -> usize {
    0
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    fn nice_of(tid: libc::id_t) -> i32 {
        // SAFETY: as above; getpriority returns the nice value.
        unsafe { libc::getpriority(libc::PRIO_PROCESS, tid) }
    }

    fn tid() -> libc::id_t {
        // SAFETY: gettid has no preconditions.
        unsafe { libc::gettid() as libc::id_t }
    }

    #[test]
    fn other_threads_are_lowered_and_the_kept_ones_are_not() {
        // In a thread of our own, so the test harness's threads are not
        // the ones whose priority matters.
        let (tx, rx) = std::sync::mpsc::channel();
        let (done_tx, done_rx) = std::sync::mpsc::channel::<()>();
        let keeper = std::thread::Builder::new()
            .name("keep-me-0".into())
            .spawn(move || {
                tx.send(tid()).unwrap();
                let _ = done_rx.recv();
            })
            .unwrap();
        let kept = rx.recv().unwrap();
        let before = nice_of(kept);
        let handle = std::thread::spawn(|| {
            let moved = lower_all_but(&["keep-me", "also-kept"]);
            (moved, nice_of(tid()))
        });
        let (moved, own) = handle.join().unwrap();
        assert!(moved >= 2, "{moved}");
        assert_eq!(own, BACKGROUND_NICE);
        assert_eq!(nice_of(tid()), BACKGROUND_NICE);
        assert_eq!(nice_of(kept), before, "the kept thread was moved");
        done_tx.send(()).unwrap();
        keeper.join().unwrap();
    }
}

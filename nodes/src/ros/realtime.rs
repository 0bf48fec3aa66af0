//! Real-time scheduling for a node's process: the `thread_priority` parameter, as
//! ros2_control's controller_manager has it (there: SCHED_FIFO 50 by default).
//!
//! With `thread_priority` P in 1..=99 every thread of the process (the async runtime's
//! workers, DDS's threads, and, by inheritance, every thread started later) runs under
//! `SCHED_FIFO` at priority P, so a busy machine's ordinary processes do not delay a
//! command. It needs `CAP_SYS_NICE` or an rtprio limit (`ulimit -r`, or
//! `/etc/security/limits.conf`: `@robot - rtprio 99`); without either the node warns and runs
//! on the normal scheduler, as ros2_control does. 0 (the default) leaves scheduling alone.
//! The kernel's real-time throttling (`/proc/sys/kernel/sched_rt_runtime_us`, 95 % by
//! default) still leaves the rest of the machine a share of every second.

/// Highest `SCHED_FIFO` priority on Linux.
pub const MAX_PRIORITY: i64 = 99;

/// Checks a `thread_priority` value (0 = off, 1..=99 = `SCHED_FIFO` priority).
pub fn check_priority(priority: i64) -> Result<(), String> {
    if (0..=MAX_PRIORITY).contains(&priority) {
        Ok(())
    } else {
        Err(format!(
            "thread_priority must be 0 (normal scheduling) or a SCHED_FIFO priority 1..={MAX_PRIORITY}, got {priority}"
        ))
    }
}

/// Puts every thread of this process under `SCHED_FIFO` at `priority`; returns how many.
#[cfg(target_os = "linux")]
pub fn set_process_fifo(priority: i64) -> Result<usize, String> {
    check_priority(priority)?;
    let param = libc::sched_param {
        sched_priority: priority as libc::c_int,
    };
    let tasks = std::fs::read_dir("/proc/self/task")
        .map_err(|e| format!("cannot list this process's threads (/proc/self/task): {e}"))?;
    let mut set = 0;
    for t in tasks.flatten() {
        let Some(tid) = t
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<libc::pid_t>().ok())
        else {
            continue;
        };
        // SAFETY: plain system call on a thread id of this process with a valid parameter.
        let rc = unsafe { libc::sched_setscheduler(tid, libc::SCHED_FIFO, &param) };
        if rc != 0 {
            let e = std::io::Error::last_os_error();
            if e.raw_os_error() == Some(libc::ESRCH) {
                continue; // the thread ended meanwhile
            }
            return Err(format!(
                "SCHED_FIFO priority {priority} refused ({e}): it needs CAP_SYS_NICE or an rtprio limit (ulimit -r) of at least {priority}; running on the normal scheduler"
            ));
        }
        set += 1;
    }
    Ok(set)
}

#[cfg(not(target_os = "linux"))]
pub fn set_process_fifo(priority: i64) -> Result<usize, String> {
    check_priority(priority)?;
    Err("SCHED_FIFO is only set on Linux; running on the normal scheduler".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn priorities_outside_sched_fifo_are_refused() {
        for ok in [0, 1, 50, 99] {
            assert!(check_priority(ok).is_ok());
        }
        for bad in [-1, 100, 1000] {
            let e = check_priority(bad).unwrap_err();
            assert!(e.contains("1..=99") && e.contains(&bad.to_string()), "{e}");
            assert!(set_process_fifo(bad).is_err());
        }
    }
}

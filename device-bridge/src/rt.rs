//! Real-time set-up of the bridge loop, through safe wrappers only: SCHED_FIFO for the calling
//! thread (`thread-priority`) and locking the process memory (`nix::sys::mman::mlockall`).
//!
//! Both need privileges (CAP_SYS_NICE / an RLIMIT_RTPRIO, CAP_IPC_LOCK / an RLIMIT_MEMLOCK
//! large enough); without them the bridge runs anyway and [`RtReport`] says what failed.
//!
//! `MCL_FUTURE` is only requested when RLIMIT_MEMLOCK is unlimited: with a finite limit a
//! later allocation beyond it would fail (and abort the process) instead of merely not being
//! locked, so only the current pages are locked then.

use serde::{Deserialize, Serialize};

/// What the real-time set-up achieved (shown in the status line and the run summary).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RtReport {
    /// `Ok(priority)` if the loop thread runs SCHED_FIFO, else the reason.
    pub sched_fifo: std::result::Result<u8, String>,
    /// `Ok(description)` of what was locked, else the reason.
    pub mlockall: std::result::Result<String, String>,
}

impl Default for RtPolicy {
    fn default() -> Self {
        Self {
            fifo_priority: 50,
            lock_memory: true,
        }
    }
}

/// What to ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RtPolicy {
    /// SCHED_FIFO priority (1–99; 0 = do not change the scheduling class). Default 50.
    pub fifo_priority: u8,
    /// Lock the process memory. Default true.
    pub lock_memory: bool,
}

impl RtPolicy {
    /// Ask for nothing (tests on a shared machine).
    pub fn none() -> Self {
        Self {
            fifo_priority: 0,
            lock_memory: false,
        }
    }
}

impl std::fmt::Display for RtReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.sched_fifo {
            Ok(p) => write!(f, "SCHED_FIFO {p}")?,
            Err(e) => write!(f, "SCHED_FIFO off ({e})")?,
        }
        match &self.mlockall {
            Ok(s) => write!(f, ", mlockall {s}"),
            Err(e) => write!(f, ", mlockall off ({e})"),
        }
    }
}

/// Apply `policy` to the calling thread / process; never fails, reports instead.
pub fn setup(policy: RtPolicy) -> RtReport {
    RtReport {
        sched_fifo: set_fifo(policy.fifo_priority),
        mlockall: if policy.lock_memory {
            lock_memory()
        } else {
            Err("not requested".into())
        },
    }
}

fn set_fifo(priority: u8) -> std::result::Result<u8, String> {
    use thread_priority::unix::{
        set_thread_priority_and_policy, thread_native_id, RealtimeThreadSchedulePolicy,
        ThreadSchedulePolicy,
    };
    use thread_priority::{ThreadPriority, ThreadPriorityValue};
    if priority == 0 {
        return Err("not requested".into());
    }
    let value = ThreadPriorityValue::try_from(priority.min(99)).map_err(|e| e.to_string())?;
    set_thread_priority_and_policy(
        thread_native_id(),
        ThreadPriority::Crossplatform(value),
        ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
    )
    .map(|()| priority.min(99))
    .map_err(|e| format!("{e:?}"))
}

fn lock_memory() -> std::result::Result<String, String> {
    use nix::sys::mman::{mlockall, MlockAllFlags};
    use nix::sys::resource::{getrlimit, Resource, RLIM_INFINITY};
    let unlimited =
        matches!(getrlimit(Resource::RLIMIT_MEMLOCK), Ok((soft, _)) if soft == RLIM_INFINITY);
    let (flags, what) = if unlimited {
        (
            MlockAllFlags::MCL_CURRENT | MlockAllFlags::MCL_FUTURE,
            "current+future",
        )
    } else {
        (MlockAllFlags::MCL_CURRENT, "current pages")
    };
    mlockall(flags)
        .map(|()| what.to_owned())
        .map_err(|e| e.to_string())
}

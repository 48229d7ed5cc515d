//! Several training runs at a time (`tactx reproduce --jobs N`).
//!
//! flex's step keeps two cores busy only part of the time (docs/speed.md), so on a small
//! machine two runs on one thread each get through the study faster than one run on both.
//! Each worker takes the next run from the list, trains and evaluates it inside a rayon pool
//! of its share of the cores, so burn's and the evaluation's parallel loops stay on that
//! share. A run's results do not depend on the thread count or on which worker ran it
//! (flex's kernels and the evaluation are deterministic at any thread count), so the report
//! is the one a sequential invocation writes; only the order in which runs finish, and so
//! their lines on the terminal and in the report's stage list, differ.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result};

use super::{Evals, Job, Stage};
use crate::eval::RunEvaluation;

/// Runs every job with `workers` at a time. On an error the workers take no new job, the
/// runs under way finish, and the error of the earliest job in the list is returned.
pub(super) fn run_parallel<F>(ctx: &Stage, jobs: &[Job], workers: usize, job: F) -> Result<Evals>
where
    F: Fn(&Stage, Job) -> Result<RunEvaluation> + Sync,
{
    let workers = workers.clamp(1, jobs.len().max(1));
    let threads = (rayon::current_num_threads() / workers).max(1);
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let evals = Mutex::new(Evals::new());
    let errors: Mutex<Vec<(usize, anyhow::Error)>> = Mutex::new(Vec::new());
    let fail = |i: usize, e: anyhow::Error| {
        failed.store(true, Ordering::SeqCst);
        errors.lock().expect("no worker panicked").push((i, e));
    };
    std::thread::scope(|s| {
        for _ in 0..workers {
            s.spawn(|| {
                let pool = match rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .context("a thread pool for a training run")
                {
                    Ok(p) => p,
                    Err(e) => return fail(0, e),
                };
                while !failed.load(Ordering::SeqCst) {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(&j) = jobs.get(i) else { break };
                    match pool.install(|| job(ctx, j)) {
                        Ok(e) => {
                            evals.lock().expect("no worker panicked").insert(j, e);
                        }
                        Err(e) => return fail(i, e),
                    }
                }
            });
        }
    });
    let mut errors = errors.into_inner().expect("no worker panicked");
    errors.sort_by_key(|(i, _)| *i);
    if let Some((_, e)) = errors.into_iter().next() {
        return Err(e);
    }
    Ok(evals.into_inner().expect("no worker panicked"))
}

//! Several independent pieces of work at a time, each on its share of the cores
//! (`tactx reproduce --jobs N`: the study's trainings and evaluations, the policy stage's
//! trainings and deployments).
//!
//! flex's step keeps two cores busy only part of the time, and a closed-loop rollout is
//! mostly one thread, so on a small machine two pieces on one thread each get through a
//! stage faster than one piece on both (docs/speed.md). Each worker takes the next item from
//! the list and runs it inside a rayon pool of its share of the current pool's threads, so
//! burn's and the evaluation's parallel loops stay on that share. The pieces' results do not
//! depend on the thread count or on which worker ran them (flex's kernels, the evaluation and
//! the simulator are deterministic at any thread count; the tests of `reproduce` and of the
//! policy study check it), so only the order in which pieces finish differs from a sequential
//! run.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use anyhow::{Context, Result};

/// Runs `f` on every item, `workers` at a time, and returns the results in the items' order.
/// With one worker the items run one after the other on the current pool. On an error the
/// workers take no new item, the items under way finish, and the error of the earliest item
/// in the list that failed is returned.
pub fn map<T, R, F>(items: &[T], workers: usize, f: F) -> Result<Vec<R>>
where
    T: Sync,
    R: Send,
    F: Fn(&T) -> Result<R> + Sync,
{
    let workers = workers.clamp(1, items.len().max(1));
    if workers == 1 {
        return items.iter().map(&f).collect();
    }
    let threads = (rayon::current_num_threads() / workers).max(1);
    let next = AtomicUsize::new(0);
    let failed = AtomicBool::new(false);
    let done: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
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
                    .context("a thread pool for a worker")
                {
                    Ok(p) => p,
                    Err(e) => return fail(0, e),
                };
                while !failed.load(Ordering::SeqCst) {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    let Some(item) = items.get(i) else { break };
                    match pool.install(|| f(item)) {
                        Ok(r) => done.lock().expect("no worker panicked")[i] = Some(r),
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
    Ok(done
        .into_inner()
        .expect("no worker panicked")
        .into_iter()
        .map(|r| r.expect("every item ran: no worker failed"))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_the_items_order_whatever_the_workers() {
        let items: Vec<u64> = (0..23).collect();
        let slow_square = |&x: &u64| -> Result<u64> {
            // Later items finish first on one worker, earlier ones on another.
            std::thread::sleep(std::time::Duration::from_millis(23 - x));
            Ok(x * x)
        };
        let one = map(&items, 1, slow_square).unwrap();
        let three = map(&items, 3, slow_square).unwrap();
        assert_eq!(one, three);
        assert_eq!(three[5], 25);
        // Each worker runs on its share of the threads.
        let threads = map(&items, 2, |_| Ok(rayon::current_num_threads())).unwrap();
        let share = (rayon::current_num_threads() / 2).max(1);
        assert!(threads.iter().all(|&t| t == share), "{threads:?}");
    }

    #[test]
    fn the_earliest_failing_item_s_error_is_returned() {
        let items: Vec<usize> = (0..10).collect();
        let e = map(&items, 2, |&i| -> Result<usize> {
            if i == 3 || i == 4 {
                std::thread::sleep(std::time::Duration::from_millis(if i == 3 {
                    30
                } else {
                    0
                }));
                anyhow::bail!("item {i} failed");
            }
            Ok(i)
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "item 3 failed");
        let e = map(&items, 1, |&i| -> Result<usize> {
            if i >= 6 {
                anyhow::bail!("item {i} failed");
            }
            Ok(i)
        })
        .unwrap_err();
        assert_eq!(e.to_string(), "item 6 failed");
    }
}

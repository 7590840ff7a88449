//! Work on waiting items spread over threads, handled in their arrival order.
//!
//! [`Pool::run`] takes the items a stage finds waiting (`next`), does each one's work (`work`,
//! on the calling thread or on one of up to `threads − 1` worker threads), and hands every
//! item with its result to `emit` strictly in arrival order, exactly as if the items had been
//! worked one by one on the calling thread. The jobs wait in one queue that every thread takes
//! from as soon as it is free: unlike a batch that takes `threads` items and waits for the
//! slowest, no thread waits while another is at work and jobs are queued (with the identify
//! stage's window costs, p50 ≈ 0.2 s and p99 ≈ 1 s, a batch of two kept a core idle for much
//! of the time).
//!
//! - The calling thread takes every waiting item it may hold, queues their jobs, then works
//!   jobs from the queue itself, emitting what is done in order between two of its jobs.
//! - Workers are started only when more than one job is queued (a lone item is worked on the
//!   calling thread, so a live stage's latency and CPU accounting are those of one thread),
//!   and then stay, blocked on the empty queue, until [`InOrder::with_pool`]'s body returns:
//!   one set of threads for the stage's whole life. Threads started and ended for every
//!   backlog left their allocator's per-thread memory behind each time (mimalloc's thread
//!   heaps, glibc's arenas): the 24 h no-kill soak read identify's private memory +6.4 %
//!   with a worker per backlog under mimalloc, against −7.8 % on one thread.
//! - At most `capacity` items are held at once (queued, at work, or done but waiting for an
//!   earlier one): the stage's borrowed input samples.
//! - [`Pool::run`] returns only when every item taken has been emitted (or `emit` said
//!   [`Flow::Stop`]) and none is waiting: no result is left between two input notifications.
//! - A panic in a worker's `work` is resumed on the calling thread, as it would be one by one.

use std::cell::{Cell, RefCell};
use std::collections::VecDeque;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::thread::{Scope, ScopedJoinHandle};

use bwim_bus::Flow;
use crossbeam_channel::{self as channel, Receiver, Sender};

/// The threads and the bound on held items of a [`Pool`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InOrder {
    /// Threads that work at once, the calling one included (≥ 1).
    pub threads: usize,
    /// Items held at once (≥ 1; 1 works one item at a time).
    pub capacity: usize,
}

/// What one [`Pool::run`] did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InOrderReport {
    /// Why it returned: [`Flow::Stop`] when `emit` said so.
    pub flow: Flow,
    /// Items worked on a worker thread (beside the calling one).
    pub on_workers: u64,
}

impl Default for InOrderReport {
    fn default() -> Self {
        InOrderReport { flow: Flow::Continue, on_workers: 0 }
    }
}

/// An item taken and its result once known (`Some(None)`: it needed no work).
struct Held<T, R> {
    item: T,
    result: Option<Option<R>>,
}

/// A job a worker finished: its sequence number and its result (or panic).
type Done<R> = (u64, std::thread::Result<R>);

/// The job queue and the worker threads of [`InOrder::with_pool`], for its body's
/// [`Pool::run`] calls.
pub struct Pool<'scope, 'env, J, R> {
    config: InOrder,
    scope: &'scope Scope<'scope, 'env>,
    work: &'scope (dyn Fn(J) -> R + Sync),
    job_tx: Sender<(u64, J)>,
    job_rx: Receiver<(u64, J)>,
    done_tx: Sender<Done<R>>,
    done_rx: Receiver<Done<R>>,
    /// Each worker's handle; it returns its thread's CPU time when the queue closes.
    workers: RefCell<Vec<ScopedJoinHandle<'scope, (f64, f64)>>>,
    /// Sequence number of the next item taken, over every run.
    seq: Cell<u64>,
}

impl InOrder {
    /// Runs `body` with a [`Pool`] that does `work`; the pool's workers (started when first
    /// needed) end when `body` returns. Returns `body`'s value and the workers' CPU time
    /// (user, system; s: their whole lives, which are their work — idle, they are blocked).
    pub fn with_pool<J, R, B>(
        &self,
        work: impl Fn(J) -> R + Sync,
        body: impl FnOnce(&Pool<'_, '_, J, R>) -> B,
    ) -> (B, (f64, f64))
    where
        J: Send,
        R: Send,
    {
        let work = &work;
        std::thread::scope(|scope| {
            let (job_tx, job_rx) = channel::unbounded::<(u64, J)>();
            let (done_tx, done_rx) = channel::unbounded::<Done<R>>();
            let pool = Pool {
                config: *self,
                scope,
                work,
                job_tx,
                job_rx,
                done_tx,
                done_rx,
                workers: RefCell::new(Vec::new()),
                seq: Cell::new(0),
            };
            let out = body(&pool);
            (out, pool.finish())
        })
    }
}

impl<'scope, J: Send + 'scope, R: Send + 'scope> Pool<'scope, '_, J, R> {
    /// Works `first` and every item `next` gives while it gives them (`None`: nothing waiting
    /// now), and emits them in order. `prepare` says what work an item needs (`None`: none; its
    /// `emit` gets `None`) as a value that can go to another thread.
    pub fn run<T>(
        &self,
        first: T,
        mut next: impl FnMut() -> Option<T>,
        prepare: impl Fn(&T) -> Option<J>,
        mut emit: impl FnMut(T, Option<R>) -> Flow,
    ) -> InOrderReport {
        let workers_max = self.config.threads.max(1) - 1;
        let capacity = self.config.capacity.max(1);
        let mut report = InOrderReport::default();
        let mut held: VecDeque<Held<T, R>> = VecDeque::new();
        // Sequence number of `held[0]`; earlier numbers are of runs that stopped (their late
        // results are dropped).
        let mut front = self.seq.get();
        let mut first = Some(first);
        // Whether item `s` is held (not one of a stopped run's) and so took the result.
        let done = |held: &mut VecDeque<Held<T, R>>, front: u64, s: u64, r: R| {
            let h = s.checked_sub(front).and_then(|i| held.get_mut(i as usize));
            h.map(|h| h.result = Some(Some(r))).is_some()
        };
        // A worker's: its panic is resumed here, as it would be one by one.
        let mut settle = |held: &mut VecDeque<Held<T, R>>, front: u64, (s, r): Done<R>| {
            let r = r.unwrap_or_else(|p| std::panic::resume_unwind(p));
            report.on_workers += u64::from(done(held, front, s, r));
        };
        'run: loop {
            while let Ok(finished) = self.done_rx.try_recv() {
                settle(&mut held, front, finished);
            }
            while held.front().is_some_and(|h| h.result.is_some()) {
                let Some(Held { item, result }) = held.pop_front() else { break };
                front += 1;
                if emit(item, result.flatten()) == Flow::Stop {
                    report.flow = Flow::Stop;
                    break 'run;
                }
            }
            // Take what is waiting.
            while held.len() < capacity {
                let Some(item) = first.take().or_else(&mut next) else { break };
                let job = prepare(&item);
                held.push_back(Held { item, result: job.is_none().then_some(None) });
                let seq = self.seq.get();
                if let Some(job) = job {
                    // Cannot fail: the pool holds a receiver.
                    let _ = self.job_tx.send((seq, job));
                }
                self.seq.set(seq + 1);
            }
            self.start_workers(workers_max);
            if let Ok((s, job)) = self.job_rx.try_recv() {
                // Taken in this run: always held.
                done(&mut held, front, s, (self.work)(job));
            } else if held.front().is_some_and(|h| h.result.is_some()) {
                // Taken just now and needing no work: emit it.
                continue;
            } else if held.is_empty() {
                break;
            } else {
                // Every queued job is at a worker's: wait for one.
                match self.done_rx.recv() {
                    Ok(finished) => settle(&mut held, front, finished),
                    // Unreachable: the pool holds a sender.
                    Err(_) => break,
                }
            }
        }
        if report.flow == Flow::Stop {
            // The jobs still queued are dropped; the ones at a worker's finish and their
            // results are dropped by the next run, whose first number is past them.
            while self.job_rx.try_recv().is_ok() {}
        }
        report
    }

    /// Starts workers, up to `max`, while more than one job is queued.
    fn start_workers(&self, max: usize) {
        let mut workers = self.workers.borrow_mut();
        while workers.len() < max && self.job_rx.len() > 1 {
            let (jobs, results, work) = (self.job_rx.clone(), self.done_tx.clone(), self.work);
            workers.push(self.scope.spawn(move || {
                for (s, job) in jobs {
                    let r = catch_unwind(AssertUnwindSafe(|| work(job)));
                    if results.send((s, r)).is_err() {
                        break;
                    }
                }
                crate::cpu::this_thread()
            }));
        }
    }

    /// Closes the queue, joins the workers and sums their CPU time. The queue is empty here:
    /// a run returns with every job it queued worked, or dropped after a stop.
    fn finish(self) -> (f64, f64) {
        let Pool { job_tx, workers, .. } = self;
        // The workers end when the queue is closed.
        drop(job_tx);
        let mut cpu = (0.0, 0.0);
        for w in workers.into_inner() {
            let (user, system) = w.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
            cpu.0 += user;
            cpu.1 += system;
        }
        cpu
    }
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::collections::VecDeque;
    use std::time::Duration;

    use super::{Flow, InOrder};

    /// Runs `body` on a thread of its own and fails the test if it has not ended in 60 s (a
    /// hang in the pool would otherwise stall the suite); its panic is the test's.
    fn guarded(body: impl FnOnce() + Send + 'static) {
        let (tx, rx) = std::sync::mpsc::channel::<()>();
        let test = std::thread::spawn(move || {
            body();
            let _ = tx.send(());
        });
        if let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
            rx.recv_timeout(Duration::from_secs(60))
        {
            panic!("the pool hung for 60 s");
        }
        test.join().unwrap_or_else(|p| std::panic::resume_unwind(p));
    }

    /// Runs `items` (each a work time in ms; negative = needs no work) through `pool` as if all
    /// were waiting at once; returns the emitted (item, result) pairs and the report.
    fn run(pool: InOrder, items: &[i64]) -> (Vec<(i64, Option<i64>)>, super::InOrderReport) {
        let mut queue: VecDeque<i64> = items.iter().copied().collect();
        let first = queue.pop_front().expect("an item");
        let queue = RefCell::new(queue);
        let mut out = Vec::new();
        let work = |ms: i64| {
            std::thread::sleep(Duration::from_millis(ms as u64));
            ms * 10
        };
        let (report, _) = pool.with_pool(work, |p| {
            p.run(
                first,
                || queue.borrow_mut().pop_front(),
                |&ms| (ms >= 0).then_some(ms),
                |item, r| {
                    out.push((item, r));
                    Flow::Continue
                },
            )
        });
        (out, report)
    }

    #[test]
    fn items_come_out_in_their_order_with_their_results_for_any_thread_count() {
        guarded(move || {
            // Uneven costs, so that later items finish first; two need no work.
            let items = [40, 1, 2, -1, 30, 0, 5, 25, 1, -1, 3, 12];
            let expected: Vec<(i64, Option<i64>)> =
                items.iter().map(|&ms| (ms, (ms >= 0).then_some(ms * 10))).collect();
            for threads in 1..=4 {
                for capacity in [1, 2, 3, 8] {
                    let (out, report) = run(InOrder { threads, capacity }, &items);
                    assert_eq!(out, expected, "threads {threads}, capacity {capacity}");
                    assert_eq!(report.flow, Flow::Continue);
                    if threads == 1 || capacity < 2 {
                        assert_eq!(report.on_workers, 0, "threads {threads}, capacity {capacity}");
                    }
                }
            }
        });
    }

    #[test]
    fn a_lone_item_is_worked_on_the_calling_thread() {
        guarded(move || {
            let caller = std::thread::current().id();
            let on = RefCell::new(Vec::new());
            let work = |x: i32| (x, std::thread::current().id());
            let (report, cpu) = InOrder { threads: 4, capacity: 8 }.with_pool(work, |p| {
                p.run(
                    7,
                    || None,
                    |&x| Some(x),
                    |_, r| {
                        on.borrow_mut().push(r.map(|(_, t)| t));
                        Flow::Continue
                    },
                )
            });
            assert_eq!(on.into_inner(), vec![Some(caller)]);
            assert_eq!(report.on_workers, 0);
            assert_eq!(cpu, (0.0, 0.0), "no worker was started");
        });
    }

    #[test]
    fn a_busy_worker_does_not_hold_up_the_calling_thread() {
        guarded(move || {
            // Whichever thread takes the first item finishes it only once the other has worked
            // the three after it (a batch of two would wait for it first: a deadlock, here a
            // timeout and `false`).
            let (tx, rx) = std::sync::mpsc::channel::<()>();
            let (tx, rx) = (std::sync::Mutex::new(tx), std::sync::Mutex::new(rx));
            let mut queue: VecDeque<i32> = [1, 2, 3].into_iter().collect();
            let mut out = Vec::new();
            let work = |x| match x {
                0 => rx.lock().is_ok_and(|rx| rx.recv_timeout(Duration::from_secs(30)).is_ok()),
                3 => tx.lock().is_ok_and(|tx| tx.send(()).is_ok()),
                _ => true,
            };
            let (report, _) = InOrder { threads: 2, capacity: 8 }.with_pool(work, |p| {
                p.run(
                    0,
                    || queue.pop_front(),
                    |&x| Some(x),
                    |x, r| {
                        out.push((x, r));
                        Flow::Continue
                    },
                )
            });
            let t = Some(true);
            assert_eq!(out, vec![(0, t), (1, t), (2, t), (3, t)], "a thread waited in vain");
            // One item (the worker took the first) or three (the calling thread did).
            assert!([1, 3].contains(&report.on_workers), "{report:?}");
        });
    }

    #[test]
    fn stop_ends_the_run_and_emits_nothing_after_it() {
        guarded(move || {
            let mut queue: VecDeque<i32> = (1..10).collect();
            let mut out = Vec::new();
            let (report, _) = InOrder { threads: 3, capacity: 6 }.with_pool(
                |x: i32| x,
                |p| {
                    p.run(
                        0,
                        || queue.pop_front(),
                        |&x| Some(x),
                        |x, _| {
                            out.push(x);
                            if x == 4 { Flow::Stop } else { Flow::Continue }
                        },
                    )
                },
            );
            assert_eq!(out, vec![0, 1, 2, 3, 4]);
            assert_eq!(report.flow, Flow::Stop);
        });
    }

    #[test]
    fn no_more_items_are_held_than_the_capacity() {
        guarded(move || {
            let held = RefCell::new(0usize);
            let most = RefCell::new(0usize);
            let mut queue: VecDeque<u64> = [50, 5, 5, 5, 5, 5, 5, 5].into_iter().collect();
            let take = || {
                let x = queue.pop_front();
                if x.is_some() {
                    let mut h = held.borrow_mut();
                    *h += 1;
                    let mut m = most.borrow_mut();
                    *m = (*m).max(*h);
                }
                x
            };
            *held.borrow_mut() += 1;
            let work = |ms| std::thread::sleep(Duration::from_millis(ms));
            InOrder { threads: 2, capacity: 3 }.with_pool(work, |p| {
                p.run(
                    20,
                    take,
                    |&x| Some(x),
                    |_, _| {
                        *held.borrow_mut() -= 1;
                        Flow::Continue
                    },
                )
            });
            assert_eq!(*held.borrow(), 0, "every item emitted");
            assert_eq!(*most.borrow(), 3, "held at most the capacity, and used it");
        });
    }

    #[test]
    #[should_panic(expected = "worker boom")]
    fn a_panic_in_a_worker_is_the_callers() {
        guarded(move || {
            let mut queue: VecDeque<i32> = [1, 2].into_iter().collect();
            let work = |x| {
                if x == 0 {
                    // The first item goes to the worker (another waits behind it).
                    panic!("worker boom");
                }
                x
            };
            InOrder { threads: 2, capacity: 4 }.with_pool(work, |p| {
                p.run(0, || queue.pop_front(), |&x| Some(x), |_, _| Flow::Continue)
            });
        });
    }

    #[test]
    fn the_workers_stay_for_every_run_and_their_time_is_counted_once() {
        guarded(move || {
            // Ten backlogs of four items, each worked by whichever thread is free: the
            // workers are the same threads in every run (a pool per run would start new
            // ones), and their CPU time is reported once, at the end.
            let caller = std::thread::current().id();
            let seen = std::sync::Mutex::new(std::collections::HashSet::new());
            let work = |x: u64| {
                let start = std::time::Instant::now();
                let mut acc = x;
                // Busy for 5 ms, so that the workers' time is more than nothing.
                while start.elapsed() < Duration::from_millis(5) {
                    acc = acc.wrapping_mul(6364136223846793005).wrapping_add(1);
                }
                if let Ok(mut s) = seen.lock() {
                    s.insert(std::thread::current().id());
                }
                std::hint::black_box(acc);
                x + 1
            };
            let mut out = Vec::new();
            let (on_workers, cpu) = InOrder { threads: 3, capacity: 4 }.with_pool(work, |p| {
                let mut on_workers = 0;
                for run in 0..10u64 {
                    let mut queue: VecDeque<u64> = (1..4).map(|k| 4 * run + k).collect();
                    let report = p.run(
                        4 * run,
                        || queue.pop_front(),
                        |&x| Some(x),
                        |x, r| {
                            out.push((x, r));
                            Flow::Continue
                        },
                    );
                    assert_eq!(report.flow, Flow::Continue);
                    on_workers += report.on_workers;
                }
                on_workers
            });
            let expected: Vec<(u64, Option<u64>)> = (0..40).map(|x| (x, Some(x + 1))).collect();
            assert_eq!(out, expected);
            let seen = seen.into_inner().unwrap_or_default();
            let workers = seen.iter().filter(|&&t| t != caller).count();
            assert!(workers <= 2, "{workers} worker threads for a pool of 3 threads");
            assert!(on_workers > 0, "no item went to a worker");
            assert!(cpu.0 + cpu.1 > 0.0, "the workers' time: {cpu:?}");
        });
    }

    #[test]
    fn a_run_after_a_stop_drops_the_stopped_runs_late_results() {
        guarded(move || {
            // Run 1 stops at its first item (0, needing no work) while the worker holds one of
            // its jobs (1 or 2: the caller works the other for 200 ms, so the worker has
            // surely taken one), blocked until run 2 is under way. Run 2's first item (10)
            // releases it and waits for the late result to be sent, so that result arrives
            // while run 2 still holds 11 and 12, which need no work: a pool that numbered run 2
            // from 0 again would give the late result to 11 or 12 and emit it.
            let caller = std::thread::current().id();
            let (release_tx, release_rx) = crossbeam_channel::bounded::<()>(1);
            let (late_tx, late_rx) = crossbeam_channel::bounded::<i32>(1);
            let blocked_once = std::sync::atomic::AtomicBool::new(false);
            let late = std::sync::Mutex::new(None);
            let work = |x: i32| {
                let on_worker = std::thread::current().id() != caller;
                if on_worker && !blocked_once.swap(true, std::sync::atomic::Ordering::SeqCst) {
                    let _ = release_rx.recv_timeout(Duration::from_secs(30));
                    let _ = late_tx.send(x);
                    return x * 100;
                }
                match x {
                    1 | 2 => std::thread::sleep(Duration::from_millis(200)),
                    10 => {
                        let _ = release_tx.send(());
                        let got = late_rx.recv_timeout(Duration::from_secs(30)).ok();
                        *late.lock().unwrap_or_else(|p| p.into_inner()) = got;
                        // The worker sends its result right after its work returns.
                        std::thread::sleep(Duration::from_millis(50));
                    }
                    _ => {}
                }
                x * 100
            };
            let mut out = Vec::new();
            InOrder { threads: 2, capacity: 4 }.with_pool(work, |p| {
                let mut queue: VecDeque<i32> = [1, 2].into_iter().collect();
                let needs = |&x: &i32| (x != 0).then_some(x);
                let stop = p.run(0, || queue.pop_front(), needs, |_, _| Flow::Stop);
                assert_eq!(stop.flow, Flow::Stop);
                let mut queue: VecDeque<i32> = [11, 12].into_iter().collect();
                p.run(
                    10,
                    || queue.pop_front(),
                    |&x| (x == 10).then_some(x),
                    |x, r| {
                        out.push((x, r));
                        Flow::Continue
                    },
                );
            });
            let late = late.into_inner().unwrap_or_else(|p| p.into_inner());
            assert!(matches!(late, Some(1 | 2)), "the worker held no job of run 1: {late:?}");
            assert_eq!(out, vec![(10, Some(1000)), (11, None), (12, None)]);
        });
    }
}

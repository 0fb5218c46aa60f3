//! Keeps two render workers half a frame apart ([`Pace`]).
//!
//! **Pacing.** Left alone, the two workers drifted into step: both started a frame within a
//! few milliseconds, shared the cores, and finished in either order, and the UI dropped 10-15%
//! of the bunny's frames as late. A worker therefore waits, before it starts a frame, until the
//! other worker's older frame has had half a mean frame time to itself ([`Pace`]); the two stay
//! half a frame apart and finish in order.

use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// Keeps two render workers half a frame apart (see the [module documentation](self)).
#[derive(Default)]
pub(super) struct Pace {
    state: Mutex<PaceState>,
    /// Signalled when a worker finishes a frame.
    finished: Condvar,
}

#[derive(Default)]
struct PaceState {
    /// Per worker: the frame it draws and when it started.
    busy: [Option<(u64, Instant)>; 2],
    /// A running mean of the time a frame takes, `None` until one was drawn.
    mean: Option<Duration>,
}

/// How long a worker must still wait before it starts frame `seq`, while the other worker
/// draws `other` (its frame and start time): until an older frame has had half a mean frame
/// time (`mean`) to itself. Zero when the other is idle, draws a newer frame, or no frame
/// time is known yet.
fn head_start_left(
    other: Option<(u64, Instant)>,
    seq: u64,
    mean: Option<Duration>,
    now: Instant,
) -> Duration {
    match (other, mean) {
        (Some((older, started)), Some(mean)) if older < seq => {
            (started + mean / 2).saturating_duration_since(now)
        }
        _ => Duration::ZERO,
    }
}

impl Pace {
    fn lock(&self) -> std::sync::MutexGuard<'_, PaceState> {
        // The state is plain data, valid whatever a panicking holder left.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Waits until worker `me` (0 or 1) may start frame `seq`, and records that it has.
    pub(super) fn start(&self, me: usize, seq: u64) {
        let mut st = self.lock();
        loop {
            let left = head_start_left(st.busy[1 - me], seq, st.mean, Instant::now());
            if left.is_zero() {
                break;
            }
            st = match self.finished.wait_timeout(st, left) {
                Ok((g, _)) => g,
                Err(e) => e.into_inner().0,
            };
        }
        st.busy[me] = Some((seq, Instant::now()));
    }

    /// Records that worker `me` finished its frame, which took `took`.
    pub(super) fn finish(&self, me: usize, took: Duration) {
        let mut st = self.lock();
        st.busy[me] = None;
        st.mean = Some(st.mean.map_or(took, |m| m.mul_f64(0.8) + took.mul_f64(0.2)));
        drop(st);
        self.finished.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use super::*;

    #[test]
    fn an_older_frame_gets_half_a_frame_time_to_itself() {
        let t0 = Instant::now();
        let ms = Duration::from_millis;
        let mean = Some(ms(40));
        // The other worker started frame 7 at t0: frame 8 waits until t0 + 20 ms.
        assert_eq!(head_start_left(Some((7, t0)), 8, mean, t0), ms(20));
        assert_eq!(head_start_left(Some((7, t0)), 8, mean, t0 + ms(15)), ms(5));
        assert_eq!(head_start_left(Some((7, t0)), 8, mean, t0 + ms(30)), ms(0));
        // No wait behind a newer frame, an idle worker, or before any frame time is known.
        assert_eq!(head_start_left(Some((9, t0)), 8, mean, t0), ms(0));
        assert_eq!(head_start_left(None, 8, mean, t0), ms(0));
        assert_eq!(head_start_left(Some((7, t0)), 8, None, t0), ms(0));
    }

    #[test]
    fn a_paced_worker_starts_when_the_other_finishes() {
        let pace = Arc::new(Pace::default());
        // A mean frame time of 10 s: only the other worker's finish can end the wait soon.
        pace.start(0, 1);
        pace.finish(0, Duration::from_secs(10));
        pace.start(0, 2);
        let p = pace.clone();
        let waiter = std::thread::spawn(move || {
            let t = Instant::now();
            p.start(1, 3);
            t.elapsed()
        });
        std::thread::sleep(Duration::from_millis(50));
        pace.finish(0, Duration::from_secs(10));
        let waited = waiter.join().expect("the waiter finishes");
        assert!(
            waited >= Duration::from_millis(40) && waited < Duration::from_secs(4),
            "waited {waited:?}"
        );
        assert_eq!(pace.lock().busy[1].map(|b| b.0), Some(3));
    }
}

//! NoiseAhead: the sensor noise of the next frame's scan grid, drawn on a spare core while the
//! physics runs.
//!
//! A pixel's noise depends on the seed, the frame's index and the pixel, not on what the frame
//! shows, so the draws of frame `n + 1`'s grid can be ready before it is rendered: the feature
//! scan then only adds them to the frame's bounds. The draws are the same whichever thread makes
//! them and whenever it does.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender, TryRecvError};
use std::sync::Arc;
use std::thread::JoinHandle;

use super::sensor_noise::SensorNoise;

/// Frames of this process whose scan took its noise from a thread that drew it ahead.
static TAKEN: AtomicU64 = AtomicU64::new(0);

/// How many frames of this process so far scanned noise drawn ahead (for the tests and the bench
/// to tell the two ways apart; the bytes are the same).
pub fn frames_drawn_ahead() -> u64 {
    TAKEN.load(Ordering::Relaxed)
}

/// The samples a feature scan reads: `xs × ys` of a frame `width` pixels wide.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanGrid {
    /// Pixels per row of the frame.
    pub width: u32,
    /// The columns, in increasing order.
    pub xs: Vec<u32>,
    /// The rows, in increasing order.
    pub ys: Vec<u32>,
}

impl ScanGrid {
    /// Every pixel of a `width × height` frame.
    pub fn whole(width: u32, height: u32) -> Self {
        ScanGrid {
            width,
            xs: (0..width).collect(),
            ys: (0..height).collect(),
        }
    }

    /// Whether this is the grid `xs × ys` of a frame `width` pixels wide.
    pub fn is(&self, width: u32, xs: &[u32], ys: &[u32]) -> bool {
        self.width == width && self.xs == xs && self.ys == ys
    }

    /// Whether this is every pixel of a `width × height` frame (its samples are increasing).
    pub fn is_whole(&self, width: u32, height: u32) -> bool {
        self.width == width
            && self.xs.len() == width as usize
            && self.ys.len() == height as usize
            && self.xs.last().is_none_or(|&x| x + 1 == width)
            && self.ys.last().is_none_or(|&y| y + 1 == height)
    }
}

/// The [`SensorNoise::offsets`] of every sample of a grid in one frame, row by row.
#[derive(Debug, Clone)]
pub struct GridNoise {
    /// The frame.
    pub index: u64,
    /// Where.
    pub grid: Arc<ScanGrid>,
    /// Per sample, row by row, the three channels' offsets and a 0.
    pub offsets: Vec<[i16; 4]>,
}

impl GridNoise {
    /// Draws them now.
    pub fn draw(
        noise: &SensorNoise,
        index: u64,
        grid: Arc<ScanGrid>,
        mut offsets: Vec<[i16; 4]>,
    ) -> Self {
        noise.grid(index, grid.width, &grid.xs, &grid.ys, &mut offsets);
        GridNoise {
            index,
            grid,
            offsets,
        }
    }

    /// This whole frame's offsets (see [`ScanGrid::is_whole`]) on the samples of `grid`, into
    /// `into`'s space: what drawing them would give.
    pub fn gather(&self, grid: Arc<ScanGrid>, mut into: Vec<[i16; 4]>) -> GridNoise {
        debug_assert!(self.grid.width == grid.width);
        let w = self.grid.width as usize;
        into.clear();
        into.reserve(grid.xs.len() * grid.ys.len());
        for &y in &grid.ys {
            let row = &self.offsets[y as usize * w..][..w];
            into.extend(grid.xs.iter().map(|&x| row[x as usize]));
        }
        GridNoise {
            index: self.index,
            grid,
            offsets: into,
        }
    }

    /// The offsets of grid row `y` if the grid has that row and its columns are `xs`.
    #[inline]
    pub fn row(&self, y: u32, xs: &[u32]) -> Option<&[[i16; 4]]> {
        if self.grid.xs != xs {
            return None;
        }
        let j = self.grid.ys.binary_search(&y).ok()?;
        Some(&self.offsets[j * xs.len()..][..xs.len()])
    }
}

/// A thread that draws one frame's grid noise at a time, ahead of the frame.
#[derive(Debug)]
pub struct NoiseAhead {
    jobs: Option<Sender<GridNoise>>,
    done: Receiver<GridNoise>,
    /// The frame whose draws are being made, if any.
    in_flight: Option<u64>,
    worker: Option<JoinHandle<()>>,
}

impl NoiseAhead {
    /// A thread drawing `noise`, or None if no thread could be started.
    pub fn start(noise: SensorNoise) -> Option<Self> {
        let (jobs, inbox) = channel::<GridNoise>();
        let (outbox, done) = channel();
        let worker = std::thread::Builder::new()
            .name("floatsim-noise-ahead".into())
            .spawn(move || {
                // Until the frame that posts the jobs is dropped.
                for job in inbox {
                    let drawn = GridNoise::draw(&noise, job.index, job.grid, job.offsets);
                    if outbox.send(drawn).is_err() {
                        return;
                    }
                }
            })
            .ok()?;
        Some(NoiseAhead {
            jobs: Some(jobs),
            done,
            in_flight: None,
            worker: Some(worker),
        })
    }

    /// Starts drawing frame `index`'s noise on `grid` (into `buffer`'s space), unless a frame
    /// is still being drawn.
    pub fn post(&mut self, index: u64, grid: Arc<ScanGrid>, buffer: Vec<[i16; 4]>) {
        if self.in_flight.is_some() {
            return;
        }
        let job = GridNoise {
            index,
            grid,
            offsets: buffer,
        };
        if let Some(jobs) = &self.jobs {
            if jobs.send(job).is_ok() {
                self.in_flight = Some(index);
            }
        }
    }

    /// Frame `index`'s noise, on the grid it was posted with, if it was posted (waiting for it to
    /// be drawn). A frame posted and not wanted (a dropped frame) is let go when it is done,
    /// without waiting for it; its buffer comes back as `Err`.
    pub fn take(&mut self, index: u64) -> Result<GridNoise, Option<Vec<[i16; 4]>>> {
        let Some(posted) = self.in_flight else {
            return Err(None);
        };
        let drawn = if posted == index {
            self.done.recv().ok()
        } else {
            match self.done.try_recv() {
                Ok(stale) => Some(stale),
                Err(TryRecvError::Empty) => return Err(None),
                Err(TryRecvError::Disconnected) => None,
            }
        };
        self.in_flight = None;
        match drawn {
            Some(n) if n.index == index => {
                TAKEN.fetch_add(1, Ordering::Relaxed);
                Ok(n)
            }
            Some(n) => Err(Some(n.offsets)),
            // The thread is gone (it panicked): no more drawing ahead.
            None => {
                self.jobs = None;
                Err(None)
            }
        }
    }
}

impl Drop for NoiseAhead {
    fn drop(&mut self) {
        // Closing the jobs' channel ends the thread after the frame it is drawing.
        self.jobs = None;
        if let Some(worker) = self.worker.take() {
            let _ = worker.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A frame's noise drawn ahead on the thread is its noise drawn now, on a grid or on the whole
    /// frame; a frame not posted is not there, nor is another frame's.
    #[test]
    fn noise_drawn_ahead_is_the_noise_drawn_now() {
        let noise = SensorNoise::new(11, 10.0, 0.01);
        let grid = Arc::new(ScanGrid {
            width: 64,
            xs: (0..64).step_by(3).collect(),
            ys: (0..48).step_by(3).collect(),
        });
        let mut ahead = NoiseAhead::start(noise.clone()).expect("a thread");
        assert!(matches!(ahead.take(3), Err(None)));
        ahead.post(3, grid.clone(), Vec::new());
        let drawn = ahead.take(3).expect("posted");
        let now = GridNoise::draw(&noise, 3, grid.clone(), Vec::new());
        assert_eq!(drawn.index, 3);
        assert_eq!(drawn.offsets, now.offsets);
        assert_eq!(drawn.offsets.len(), 22 * 16);
        // A whole frame drawn ahead, gathered on the grid: the grid's own draws.
        let whole = Arc::new(ScanGrid::whole(64, 48));
        assert!(whole.is_whole(64, 48) && !grid.is_whole(64, 48));
        ahead.post(4, whole.clone(), drawn.offsets);
        let four = ahead.take(4).expect("posted");
        assert_eq!(four.offsets.len(), 64 * 48);
        let gathered = four.gather(grid.clone(), Vec::new());
        let now = GridNoise::draw(&noise, 4, grid.clone(), Vec::new());
        assert_eq!((gathered.index, &gathered.offsets), (4, &now.offsets));
        // Posted for frame 5, asked for frame 6 (5 was dropped): not the other frame's.
        ahead.post(5, grid.clone(), Vec::new());
        assert!(ahead.take(6).is_err());
    }
}

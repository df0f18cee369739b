//! The paper's data layout (docs/method.md §6.3): the dataset split, the two sequences, and the
//! cyclic reading of a motion's blocks. Pure functions over sample indices.
use std::ops::Range;

use super::{Dataset, EmgRecording, Motion, Sequence};

/// Tgen: steps per episode, and so per sequence (docs/method.md §2).
pub const SEQUENCE_STEPS: usize = 1200;

/// A run of consecutive steps with one motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment {
    pub motion: Motion,
    pub steps: usize,
}

const fn seg(motion: Motion, steps: usize) -> Segment {
    Segment { motion, steps }
}

/// Sequence 1 (docs/method.md §6.3): grasp and open alternate, grasp first, in segments that
/// shrink 300, 300, 200, 200, 100, 100 steps (the switching speeds up).
const SEQUENCE_1: [Segment; 6] = [
    seg(Motion::Grasp, 300),
    seg(Motion::Open, 300),
    seg(Motion::Grasp, 200),
    seg(Motion::Open, 200),
    seg(Motion::Grasp, 100),
    seg(Motion::Open, 100),
];

/// Sequence 2 (docs/method.md §6.3): grasp for steps 1–750, open for 751–1200.
const SEQUENCE_2: [Segment; 2] = [seg(Motion::Grasp, 750), seg(Motion::Open, 450)];

/// The segments of a sequence, in step order; their steps sum to [`SEQUENCE_STEPS`].
pub fn segments(sequence: Sequence) -> &'static [Segment] {
    match sequence {
        Sequence::One => &SEQUENCE_1,
        Sequence::Two => &SEQUENCE_2,
    }
}

/// ϕ(t) for every step of a sequence (index 0 is step 1).
pub fn step_motions(sequence: Sequence) -> Vec<Motion> {
    segments(sequence)
        .iter()
        .flat_map(|s| std::iter::repeat_n(s.motion, s.steps))
        .collect()
}

/// The sample ranges of `motion` that belong to `dataset`, in recorded order.
///
/// Per block only whole iEMG windows count: a block's trailing `len % temg` samples are not
/// used (none in the paper's layout, whose blocks are 200 windows). Of the motion's `F`
/// whole windows, the first `⌊F/2⌋` (in recorded order) are dataset 1, the other `⌈F/2⌉`
/// dataset 2; a range may end or start inside a block, always on a window boundary. For the
/// paper's recording (alternating 200-frame blocks, grasp first, 3200 frames) this is the
/// paper's in-order split: dataset 1 = frames 1–1600 = grasp and open blocks 1–4 each.
/// `temg` 0 is treated as 1.
pub fn dataset_ranges(
    recording: &EmgRecording,
    temg: usize,
    dataset: Dataset,
    motion: Motion,
) -> Vec<Range<usize>> {
    let temg = temg.max(1);
    let blocks = || recording.blocks.iter().filter(|b| b.motion == motion);
    let frames: usize = blocks().map(|b| b.len / temg).sum();
    let (first, last) = match dataset {
        Dataset::One => (0, frames / 2),
        Dataset::Two => (frames / 2, frames),
    };
    // Walk the blocks, keeping the windows [first, last) of the motion's frame count.
    let mut ranges = Vec::new();
    let mut seen = 0;
    for block in blocks() {
        let count = block.len / temg;
        let lo = first.clamp(seen, seen + count);
        let hi = last.clamp(seen, seen + count);
        if hi > lo {
            let start = block.start + (lo - seen) * temg;
            ranges.push(start..start + (hi - lo) * temg);
        }
        seen += count;
    }
    ranges
}

/// Reads a motion's ranges in order, `unit` indices at a time (a sample in realtime, a
/// window's first sample in the paper base), starting over at the first range after the
/// last (docs/method.md §6.3: a too-short recording is cycled through its blocks in order).
#[derive(Clone, Debug)]
pub struct MotionCursor {
    ranges: Vec<Range<usize>>,
    unit: usize,
    range: usize,
    next: usize,
    taken: usize,
    available: usize,
}

impl MotionCursor {
    /// `None` if the ranges hold no whole unit.
    pub fn new(ranges: Vec<Range<usize>>, unit: usize) -> Option<MotionCursor> {
        let unit = unit.max(1);
        let available = ranges.iter().map(|r| r.len() / unit).sum();
        if available == 0 {
            return None;
        }
        let ranges: Vec<Range<usize>> = ranges.into_iter().filter(|r| r.len() >= unit).collect();
        let next = ranges[0].start;
        Some(MotionCursor {
            ranges,
            unit,
            range: 0,
            next,
            taken: 0,
            available,
        })
    }

    /// The next unit's first index.
    pub fn next_index(&mut self) -> usize {
        let index = self.next;
        self.taken += 1;
        self.next += self.unit;
        let current = &self.ranges[self.range];
        if self.next + self.unit > current.end {
            self.range = (self.range + 1) % self.ranges.len();
            self.next = self.ranges[self.range].start;
        }
        index
    }

    /// Units read so far.
    pub fn taken(&self) -> usize {
        self.taken
    }

    /// Whole units in one pass over the ranges.
    pub fn available(&self) -> usize {
        self.available
    }

    /// Ranges (blocks or parts of blocks) in one pass.
    pub fn blocks(&self) -> usize {
        self.ranges.len()
    }
}

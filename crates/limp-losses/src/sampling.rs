//! Reproducible random choice of source rows for the sampled (cheaper, unbiased) estimates.
//!
//! A trainer hands one `u64` seed per step; each decoded shape of the batch derives its own
//! stream from it with [`mix_seed`], so the rows chosen do not depend on how rayon schedules
//! the shapes. The generator is SplitMix64 (Steele, Lea and Flood 2014): tiny, fast and good
//! enough to pick rows; it is not meant for cryptography.

/// SplitMix64 pseudo-random generator.
#[derive(Debug, Clone)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator whose whole sequence is fixed by `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform integer in `0..bound` (rejection sampling, so without modulo bias).
    ///
    /// # Panics
    /// If `bound` is zero.
    pub fn below(&mut self, bound: u64) -> u64 {
        assert!(bound > 0, "SplitMix64::below needs a positive bound");
        // Values at or above `zone` would make some residues more likely than others.
        let zone = u64::MAX - u64::MAX % bound;
        loop {
            let value = self.next_u64();
            if value < zone {
                return value % bound;
            }
        }
    }
}

/// Derives the seed of sub-stream `stream` (for example the index of a shape in a batch)
/// from a step seed, so that streams are independent of each other and of the schedule.
pub fn mix_seed(seed: u64, stream: u64) -> u64 {
    let mut generator = SplitMix64::new(seed ^ stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
    generator.next_u64()
}

/// `count` distinct vertices of `0..num_vertices`, uniformly at random without replacement,
/// sorted increasingly. With `count >= num_vertices` every vertex is returned.
///
/// Every vertex is chosen with the same probability `count / num_vertices`, which is what makes
/// the sampled-row estimates of the loss terms unbiased.
pub fn sample_source_rows(num_vertices: usize, count: usize, seed: u64) -> Vec<u32> {
    let count = count.min(num_vertices);
    let mut generator = SplitMix64::new(seed);
    // === Partial Fisher–Yates shuffle: the first `count` slots are a uniform sample.
    let mut vertices: Vec<u32> = (0..num_vertices as u32).collect();
    for slot in 0..count {
        let pick = slot + generator.below((num_vertices - slot) as u64) as usize;
        vertices.swap(slot, pick);
    }
    vertices.truncate(count);
    vertices.sort_unstable();
    vertices
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_distinct_sorted_and_reproducible() {
        let first = sample_source_rows(100, 30, 7);
        let again = sample_source_rows(100, 30, 7);
        let other = sample_source_rows(100, 30, 8);
        assert_eq!(first, again);
        assert_ne!(first, other);
        assert_eq!(first.len(), 30);
        assert!(first.windows(2).all(|w| w[0] < w[1]));
        assert!(first.iter().all(|&v| v < 100));
        assert_eq!(sample_source_rows(5, 9, 1), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn every_vertex_is_equally_likely() {
        // 20 000 draws of 3 out of 10: each vertex expected 6 000 times; a binomial standard
        // deviation is about 65, so 5 % (300) is far outside chance.
        let mut counts = [0usize; 10];
        for seed in 0..20_000 {
            for v in sample_source_rows(10, 3, mix_seed(99, seed)) {
                counts[v as usize] += 1;
            }
        }
        for (vertex, &count) in counts.iter().enumerate() {
            assert!((count as f64 - 6000.0).abs() < 300.0, "vertex {vertex} drawn {count} times");
        }
    }

    #[test]
    fn below_stays_in_range() {
        let mut generator = SplitMix64::new(3);
        for bound in 1..50 {
            for _ in 0..20 {
                assert!(generator.below(bound) < bound);
            }
        }
    }
}

//! Philox4x32-10: a counter-based generator, so that any pixel's noise is a pure function of the
//! seed, the frame and the pixel (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3",
//! SC 2011; the constants of Random123).

/// The multipliers of the two rounds' 32 × 32 → 64 bit products.
const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
/// The Weyl increments of the key between rounds (golden ratio and √3 − 1).
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

/// Four 32-bit words that look random, from a 128-bit `counter` and a 64-bit `key`: ten rounds of
/// Philox4x32. A bijection of the counter for each key, so distinct counters never share a draw.
#[inline]
pub fn philox4x32(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let [mut c0, mut c1, mut c2, mut c3] = counter;
    let [mut k0, mut k1] = key;
    for round in 0..10 {
        if round > 0 {
            k0 = k0.wrapping_add(W0);
            k1 = k1.wrapping_add(W1);
        }
        let p0 = u64::from(M0) * u64::from(c0);
        let p1 = u64::from(M1) * u64::from(c2);
        let (hi0, lo0) = ((p0 >> 32) as u32, p0 as u32);
        let (hi1, lo1) = ((p1 >> 32) as u32, p1 as u32);
        (c0, c1, c2, c3) = (hi1 ^ c1 ^ k0, lo1, hi0 ^ c3 ^ k1, lo0);
    }
    [c0, c1, c2, c3]
}

/// [`philox4x32`] of `N` counters under one key, computed side by side: the lanes' multiplies
/// are independent, so the processor overlaps them instead of waiting on one chain of ten rounds.
///
/// Kept out of line: inlined into a row loop, rustc 1.95 (LLVM 22) at opt-level 3 vectorised it
/// with spills, slower, and on some shapes gave blocks that differ from [`philox4x32`]'s. Out of
/// line, with each word of all lanes in one array, it becomes vector multiplies (`pmuludq`)
/// without spills.
#[inline(never)]
pub fn philox4x32_lanes<const N: usize>(counters: [[u32; 4]; N], key: [u32; 2]) -> [[u32; 4]; N] {
    // Word by word across the lanes (each word of all lanes in one array), so that a round is
    // the same operation on N numbers at once: what the compiler turns into vector multiplies.
    let mut c: [[u32; N]; 4] = std::array::from_fn(|w| counters.map(|lane| lane[w]));
    let [mut k0, mut k1] = key;
    for round in 0..10 {
        if round > 0 {
            k0 = k0.wrapping_add(W0);
            k1 = k1.wrapping_add(W1);
        }
        let [c0, c1, c2, c3] = c;
        let mut next = [[0u32; N]; 4];
        for lane in 0..N {
            let p0 = u64::from(M0) * u64::from(c0[lane]);
            let p1 = u64::from(M1) * u64::from(c2[lane]);
            next[0][lane] = (p1 >> 32) as u32 ^ c1[lane] ^ k0;
            next[1][lane] = p1 as u32;
            next[2][lane] = (p0 >> 32) as u32 ^ c3[lane] ^ k1;
            next[3][lane] = p0 as u32;
        }
        c = next;
    }
    std::array::from_fn(|lane| [c[0][lane], c[1][lane], c[2][lane], c[3][lane]])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Random123's known-answer vectors for philox4x32 with 10 rounds (`kat_vectors`).
    #[test]
    fn matches_the_known_answers_of_random123() {
        assert_eq!(
            philox4x32([0; 4], [0; 2]),
            [0x6627_e8d5, 0xe169_c58d, 0xbc57_ac4c, 0x9b00_dbd8]
        );
        assert_eq!(
            philox4x32([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f_276d, 0x41c8_3b0e, 0xa20b_c7c6, 0x6d54_51fd]
        );
        assert_eq!(
            philox4x32(
                [0x243f_6a88, 0x85a3_08d3, 0x1319_8a2e, 0x0370_7344],
                [0xa409_3822, 0x299f_31d0]
            ),
            [0xd16c_fe09, 0x94fd_cceb, 0x5001_e420, 0x2412_6ea1]
        );
    }

    #[test]
    fn side_by_side_lanes_give_the_blocks_of_one_counter_at_a_time() {
        let key = [0xa409_3822, 0x299f_31d0];
        let counters: [[u32; 4]; 8] = std::array::from_fn(|i| {
            let i = i as u32;
            [i.wrapping_mul(0x9e37_79b9), 7 + i, u32::MAX - i, i << 20]
        });
        let lanes = philox4x32_lanes(counters, key);
        for (c, got) in counters.iter().zip(lanes) {
            assert_eq!(got, philox4x32(*c, key), "counter {c:?}");
        }
        // Other widths, and many counters and keys.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u32
        };
        for _ in 0..200 {
            let key = [next(), next()];
            let three: [[u32; 4]; 3] = std::array::from_fn(|_| [next(), next(), next(), next()]);
            for (c, got) in three.iter().zip(philox4x32_lanes(three, key)) {
                assert_eq!(got, philox4x32(*c, key), "counter {c:?}, key {key:?}");
            }
            let one = [[next(), next(), next(), next()]];
            assert_eq!(philox4x32_lanes(one, key)[0], philox4x32(one[0], key));
        }
    }
}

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

/// [`philox4x32`] of `N` counters under one key, given and returned word by word: `words[w][i]`
/// is word `w` of counter `i`.
///
/// Eight counters at a time: the lanes' multiplies are independent, so they run as vector
/// multiplies, and two registers of four lanes hide each other's latency instead of waiting on
/// one chain of ten rounds. Word by word, a frame's counters (which share three words) need no
/// transposing.
#[inline(never)]
pub fn philox4x32_words<const N: usize>(words: [[u32; N]; 4], key: [u32; 2]) -> [[u32; N]; 4] {
    let mut out = [[0u32; N]; 4];
    for g in 0..N.div_ceil(8) {
        // A short last group fills its empty lanes with zeros, and ignores them.
        let group = words.map(|w| std::array::from_fn(|i| w.get(8 * g + i).copied().unwrap_or(0)));
        for (o, w) in out.iter_mut().zip(philox4x32_x8(group, key)) {
            for (i, v) in w.into_iter().enumerate() {
                if let Some(o) = o.get_mut(8 * g + i) {
                    *o = v;
                }
            }
        }
    }
    out
}

/// Eight Philox4x32-10 blocks in SSE2 registers: per word of the counters, two registers of four
/// lanes.
///
/// `pmuludq` multiplies the even lanes' words to 64 bits; the odd lanes, shifted down, take a
/// second one. Masks and shifts then put each product's halves back in its lane, with no
/// shuffle.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn philox4x32_x8(words: [[u32; 8]; 4], key: [u32; 2]) -> [[u32; 8]; 4] {
    use safe_arch::{
        bitand_m128i, bitor_m128i, bitxor_m128i, m128i, mul_widen_u32_odd_m128i,
        set_splat_i32_m128i, set_splat_i64_m128i, shl_imm_u64_m128i, shr_imm_u64_m128i,
    };
    let low = set_splat_i64_m128i(0xffff_ffff);
    let high = set_splat_i64_m128i(!0xffff_ffff);
    // The high and low halves of `m · c` in each lane.
    let product = |m: m128i, c: m128i| {
        let even = mul_widen_u32_odd_m128i(c, m);
        let odd = mul_widen_u32_odd_m128i(shr_imm_u64_m128i::<32>(c), m);
        let hi = bitor_m128i(shr_imm_u64_m128i::<32>(even), bitand_m128i(odd, high));
        let lo = bitor_m128i(bitand_m128i(even, low), shl_imm_u64_m128i::<32>(odd));
        (hi, lo)
    };
    let splat = |v: u32| set_splat_i32_m128i(v as i32);
    let (m0, m1) = (splat(M0), splat(M1));
    // c[w][r]: word w of lanes 4r .. 4r + 3.
    let mut c: [[m128i; 2]; 4] = words
        .map(|w| [0, 1].map(|r| m128i::from(std::array::from_fn::<u32, 4, _>(|i| w[4 * r + i]))));
    let [mut k0, mut k1] = key;
    for round in 0..10 {
        if round > 0 {
            k0 = k0.wrapping_add(W0);
            k1 = k1.wrapping_add(W1);
        }
        let (kk0, kk1) = (splat(k0), splat(k1));
        for r in 0..2 {
            let (hi0, lo0) = product(m0, c[0][r]);
            let (hi1, lo1) = product(m1, c[2][r]);
            c[0][r] = bitxor_m128i(bitxor_m128i(hi1, c[1][r]), kk0);
            c[1][r] = lo1;
            c[2][r] = bitxor_m128i(bitxor_m128i(hi0, c[3][r]), kk1);
            c[3][r] = lo0;
        }
    }
    c.map(|[a, b]| {
        let (a, b) = (<[u32; 4]>::from(a), <[u32; 4]>::from(b));
        std::array::from_fn(|i| if i < 4 { a[i] } else { b[i - 4] })
    })
}

/// [`philox4x32`] of eight counters, one after the other (no SSE2).
#[cfg(not(target_arch = "x86_64"))]
#[inline(always)]
fn philox4x32_x8(words: [[u32; 8]; 4], key: [u32; 2]) -> [[u32; 8]; 4] {
    let blocks: [[u32; 4]; 8] = std::array::from_fn(|i| philox4x32(words.map(|w| w[i]), key));
    std::array::from_fn(|w| blocks.map(|b| b[w]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// [`philox4x32_words`] of `N` whole counters, block by block.
    fn philox4x32_lanes<const N: usize>(counters: [[u32; 4]; N], key: [u32; 2]) -> [[u32; 4]; N] {
        let words = philox4x32_words(std::array::from_fn(|w| counters.map(|c| c[w])), key);
        std::array::from_fn(|lane| words.map(|w| w[lane]))
    }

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
        let mut next = xorshift(0x2545_f491_4f6c_dd1du64);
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

    /// Marsaglia's xorshift64 from `seed`, its low words: counters and keys that look random.
    fn xorshift(mut x: u64) -> impl FnMut() -> u32 {
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x as u32
        }
    }

    /// Word by word, over two groups of eight and a short third (whose empty lanes must not
    /// leak into the counters given).
    #[test]
    fn word_by_word_gives_the_blocks_of_one_counter_at_a_time() {
        let mut next = xorshift(0x9e37_79b9_7f4a_7c15u64);
        for _ in 0..100 {
            let key = [next(), next()];
            let words: [[u32; 19]; 4] = std::array::from_fn(|_| std::array::from_fn(|_| next()));
            let got = philox4x32_words(words, key);
            for i in 0..19 {
                let want = philox4x32(words.map(|w| w[i]), key);
                assert_eq!(got.map(|w| w[i]), want, "counter {i}, key {key:?}");
            }
        }
    }
}

//! shaders/common/udiv.glsl's division (a float quotient corrected by one
//! step each way), which the interleaving's index arithmetic uses instead
//! of integer division (scalar per lane on lavapipe), against integer
//! division at both ends of each quotient's run of numerators, over its
//! stated domain: 0 < d < 2^24, ⌊n / d⌋ < 2^20, n + d < 2^32.
mod common;

#[test]
fn udiv_is_integer_division_over_its_domain() {
    let gpu = common::validated_gpu();
    let mut rng = vplab::sampling::SplitMix64(5);
    let mut pairs: Vec<[u32; 2]> = Vec::new();
    let mut push = |d: u64, k: u64| {
        // The first and last numerator of quotient k.
        for n in [k * d, k * d + d - 1] {
            if n + d < 1 << 32 && n / d < 1 << 20 {
                pairs.push([n as u32, d as u32]);
            }
        }
    };
    let mut divisors: Vec<u64> = (1..=1u64 << 15).collect();
    divisors.extend((0..4096).map(|_| (1 << 15) + rng.next_u64() % ((1 << 24) - (1 << 15))));
    for d in divisors {
        // The largest quotient the domain allows for d.
        let top = ((1u64 << 20) - 1).min(((1u64 << 32) - 2 * d) / d);
        for k in [0, 1, 2, 3, top / 2, top.saturating_sub(1), top, rng.next_u64() % (top + 1)] {
            push(d, k);
        }
    }
    let input: Vec<u32> = pairs.iter().flatten().copied().collect();
    let out =
        vplab::passes::compute::probe(&gpu, "udiv_probe", &[], &[], (0, 1), &input, 2 * pairs.len(), pairs.len() as u32).unwrap();
    let mut wrong = Vec::new();
    for (p, q) in pairs.iter().zip(out.chunks_exact(2)) {
        let (n, d) = (p[0], p[1]);
        if q != [n / d, n % d] {
            wrong.push((n, d, q[0], q[1]));
        }
    }
    assert!(pairs.len() > 250_000, "{} pairs", pairs.len());
    assert!(
        wrong.is_empty(),
        "{} of {} wrong, e.g. (n, d, ⌊n/d⌋, n mod d) {:?}",
        wrong.len(),
        pairs.len(),
        &wrong[..wrong.len().min(5)]
    );
}

use rayon::prelude::*;
#[test]
fn bw() {
    let v: Vec<u64> = (0..(64u64 << 20) / 8).collect();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let s: u64 = v.iter().copied().fold(0, |a, b| a.wrapping_add(b));
        let t1 = t.elapsed();
        let t = std::time::Instant::now();
        let s2: u64 = v.par_chunks(1 << 16).map(|c| c.iter().copied().fold(0, |a: u64, b| a.wrapping_add(b))).reduce(|| 0, |a, b| a.wrapping_add(b));
        let t2 = t.elapsed();
        eprintln!("64MB: 1 thread {:?} ({:.1} GB/s), rayon {:?} ({:.1} GB/s) {}", t1, 0.064 / t1.as_secs_f64(), t2, 0.064 / t2.as_secs_f64(), s == s2);
    }
}

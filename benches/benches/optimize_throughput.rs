//! Optimizer throughput on 1 and 2 worker threads: one generation of eight
//! candidates of the `sidewinding_rough` preset (sidewinding on rough
//! ground), each run 4 s. Evaluations per second = 8 / the time of one
//! generation; the ratio of the two thread counts is the scaling.
//!
//! ```text
//! cargo bench -p serpens_benches --bench optimize_throughput
//! ```

use divan::Bencher;
use serpens::cli::optimize::evaluate_many;
use serpens::scene::optimize::Optimization;

fn main() {
    divan::main();
}

/// The preset's search, with 4 s runs, and its first generation's candidates.
fn generation() -> (Optimization, Vec<Vec<f64>>) {
    let preset = serpens::scene::presets::find("sidewinding_rough").expect("the preset exists");
    let mut opt = Optimization::from_preset(preset).expect("a valid preset");
    opt.duration = 4.0;
    let mut es = serpens_optimize::CmaEs::new(opt.start.clone(), opt.sigma, Some(8), opt.seed);
    let candidates = es
        .ask()
        .into_iter()
        .map(|c| opt.values(&c.into_iter().map(serpens_optimize::reflect).collect::<Vec<f64>>()))
        .collect();
    (opt, candidates)
}

#[divan::bench(args = [1, 2], sample_count = 5, sample_size = 1)]
fn eight_evaluations(bencher: Bencher, threads: usize) {
    let (opt, candidates) = generation();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("threads start");
    let stop = std::sync::atomic::AtomicBool::new(false);
    bencher.bench_local(|| evaluate_many(&opt, &candidates, &pool, &stop, |_, _| {}));
}

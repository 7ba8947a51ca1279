//! One CPG step (RK4 over every θ, y, z, plus the start-up mask): the ECS
//! plugin against a flat-array loop over the same kernel, and against the
//! kernel's scalar reference (one neuron at a time, as the equations read:
//! `RhsKernel::Reference`, the kernel before it was vectorized).
//!
//! ```text
//! cargo bench -p serpens_benches --bench cpg_step
//! ```
//!
//! Throughput is reported in joints (joint-steps per second).

use divan::Bencher;
use divan::counter::ItemsCount;
use serpens::prelude::*;
use serpens_model::kernel::RhsKernel;

fn main() {
    divan::main();
}

const DT: f64 = 1.0 / 240.0;

/// `units` units sharing `joints` joints, chained RGL couplings, a travelling wave.
fn network(units: usize, joints: usize) -> NetworkSpec {
    let names: Vec<String> = (0..units).map(|u| format!("u{u}")).collect();
    let mut b = NetworkBuilder::new("bench");
    for name in &names {
        b = b.unit(UnitBuilder::new(name, joints / units).amplitude(0.5).lag(0.5));
    }
    for w in names.windows(2) {
        b = b.rhythm_coupling(&w[0], &w[1], 80.0, 0.8);
    }
    b.build().expect("valid")
}

const SIZES: [(usize, usize); 5] = [(2, 12), (2, 120), (2, 1200), (10, 120), (10, 1200)];

#[divan::bench(args = SIZES)]
fn flat(bencher: Bencher, (units, joints): (usize, usize)) {
    let mut cpg = FlatCpg::new(&network(units, joints), DT);
    for _ in 0..240 {
        cpg.step().unwrap();
    }
    bencher.counter(ItemsCount::new(joints)).bench_local(|| cpg.step().unwrap());
}

#[divan::bench(args = SIZES)]
fn reference(bencher: Bencher, (units, joints): (usize, usize)) {
    let mut cpg = FlatCpg::new(&network(units, joints), DT);
    cpg.cpg.system.set_kernel(RhsKernel::Reference);
    for _ in 0..240 {
        cpg.step().unwrap();
    }
    bencher.counter(ItemsCount::new(joints)).bench_local(|| cpg.step().unwrap());
}

#[divan::bench(args = SIZES)]
fn ecs(bencher: Bencher, (units, joints): (usize, usize)) {
    let mut world = World::new();
    let mut schedule = Schedule::default();
    CpgPlugin::new(DT).add_to(&mut world, &mut schedule);
    spawn_network(&mut world, &network(units, joints)).unwrap();
    for _ in 0..240 {
        schedule.run(&mut world);
    }
    bencher.counter(ItemsCount::new(joints)).bench_local(|| schedule.run(&mut world));
}

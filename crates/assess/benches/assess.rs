//! RBF training, assessment and streaming (criterion).
//!
//! `cargo bench -p hsa-assess`; `benchmarks/compare.py` sets whole fits
//! beside the NumPy newrb reference.

use std::hint::black_box;
use std::sync::OnceLock;

use criterion::{Criterion, criterion_group, criterion_main};
use hsa_assess::{Assessor, AssessorConfig, Matrix, RbfConfig};
use hsa_plant::{Run, Scenario, Simulation};

fn run(scenario: Scenario, seed: u64) -> Run {
    let mut sim = Simulation::scenario(scenario);
    sim.config.noise_std = 2e-4;
    sim.config.seed = Some(seed);
    sim.run().expect("a valid simulation")
}

fn model() -> &'static Assessor {
    static MODEL: OnceLock<Assessor> = OnceLock::new();
    MODEL.get_or_init(|| {
        let train = run(Scenario::Normal, 1);
        AssessorConfig::default()
            .fit(&train.r, &train.y)
            .expect("a normal run fits")
            .assessor
    })
}

/// 4 inputs uniform in [-1, 1], a smooth target.
fn problem(q: usize) -> (Matrix, Matrix) {
    let mut state = 1u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let x: Vec<f64> = (0..q * 4).map(|_| uniform()).collect();
    let t = (0..q)
        .map(|i| (2.0 * x[4 * i]).sin() * x[4 * i + 1].cos() + x[4 * i + 2] * x[4 * i + 3])
        .collect();
    (Matrix::new(q, 4, x).expect("q x 4"), Matrix::column(t))
}

/// One pick: the difference between fits of 2 and 1 neurons is one pick
/// and one kernel product; both are shown.
fn rbf_pick(c: &mut Criterion) {
    let (x, t) = problem(2000);
    for neurons in [1, 2] {
        let cfg = RbfConfig {
            spread: 2.0,
            max_neurons: Some(neurons),
            ..Default::default()
        };
        c.bench_function(&format!("rbf fit, Q = 2000, {neurons} neuron(s)"), |b| {
            b.iter(|| cfg.fit(black_box(&x), &t).expect("fits"))
        });
    }
}

fn assess(c: &mut Criterion) {
    let test = run(Scenario::Leakage, 5);
    let model = model();
    c.bench_function("assess a 600 s run (6000 samples)", |b| {
        b.iter(|| model.assess(black_box(&test.r), &test.y).expect("assesses"))
    });
}

fn stream_push(c: &mut Criterion) {
    let test = run(Scenario::Leakage, 5);
    let mut stream = model().stream().expect("a valid model");
    let mut k = 0;
    c.bench_function("Stream::push (one sample)", |b| {
        b.iter(|| {
            k = (k + 1) % test.r.len();
            stream.push(black_box(test.r[k]), test.y[k])
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = rbf_pick, assess, stream_push
}
criterion_main!(benches);

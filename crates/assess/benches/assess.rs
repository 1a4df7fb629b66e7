//! RBF training, assessment and streaming (criterion).
//!
//! `cargo bench -p hsa-assess`; `benchmarks/compare.py` sets whole fits
//! beside the NumPy newrb reference.

use std::hint::black_box;
use std::sync::OnceLock;

use criterion::{Criterion, criterion_group, criterion_main};
use hsa_assess::{Assessor, AssessorConfig, Matrix, MatrixRef, RbfConfig};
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

/// Naming spots: a diagnoser of 5 faults over 19 health features (a model
/// with three extra channels), learnt from 1 or 3 examples per fault (as
/// many components), 1000 spots a call.
fn name_spots(c: &mut Criterion) {
    use hsa_assess::diagnosis::{DiagnoserConfig, Example};
    let k = 19;
    let noise = |i: usize| ((i.wrapping_mul(2_654_435_761) % 1_000_003) as f64 / 1_000_003.0) - 0.5;
    let spots = |axis: usize, seed: usize, n: usize| -> Vec<f64> {
        (0..n * k)
            .map(|e| if e % k == axis { 10.0 } else { 0.0 } + 3.0 * noise(seed * 7919 + e))
            .collect()
    };
    let test = spots(2, 99, 1000);
    for per_fault in [1, 3] {
        let data: Vec<(String, Vec<f64>)> = (0..5 * per_fault)
            .map(|e| {
                let fault = e / per_fault;
                (
                    format!("fault{fault}"),
                    spots(fault + e % per_fault, e, 100),
                )
            })
            .collect();
        let alarm = vec![true; 100];
        let examples: Vec<Example<'_>> = data
            .iter()
            .map(|(label, d)| Example {
                label,
                deviation: MatrixRef::new(100, k, d).expect("100 x k"),
                alarm: &alarm,
            })
            .collect();
        let names = (0..k - 1).map(|j| format!("f{j}")).collect();
        let diagnoser = DiagnoserConfig::default()
            .fit(names, &examples)
            .expect("fits");
        let (mut p, mut scratch) = (vec![0.0; 5], vec![0.0; diagnoser.scratch_len()]);
        let name = format!(
            "Diagnoser::name_into, 1000 spots (19 features, 5 faults x {per_fault} components)"
        );
        c.bench_function(&name, |b| {
            b.iter(|| {
                test.chunks_exact(k)
                    .filter_map(|d| {
                        diagnoser
                            .name_into(black_box(d), &mut p, &mut scratch)
                            .unwrap()
                    })
                    .count()
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20);
    targets = rbf_pick, assess, stream_push, name_spots
}
criterion_main!(benches);

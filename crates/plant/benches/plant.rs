//! The plant's integration step and a simulated second (criterion).
//!
//! `cargo bench -p hsa-plant`; `benchmarks/compare.py` sets the 600 s run
//! beside a numba implementation of the same equations.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hsa_plant::{Plant, PlantParams, Scenario, Simulation, State};

fn step(c: &mut Criterion) {
    let plant = Plant::new(PlantParams::default()).expect("default parameters");
    let mut state = State::at_rest(plant.params());
    state.xs = 0.3;
    c.bench_function("plant step (RK4, dt 5e-5)", |b| {
        b.iter(|| plant.step(black_box(&state), 10.0, 5e-5, 0.05))
    });
}

fn one_second(c: &mut Criterion) {
    let mut sim = Simulation::scenario(Scenario::Leakage);
    sim.config.duration = 1.0;
    c.bench_function("simulate 1 s (20 000 steps)", |b| {
        b.iter(|| sim.run().expect("a valid simulation"))
    });
}

criterion_group!(benches, step, one_second);
criterion_main!(benches);

//! `Stream::push` allocates nothing: a counting global allocator.
#![cfg(feature = "train")]
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use hsa_assess::diagnosis::{DiagnoserConfig, Example};
use hsa_assess::{AssessorConfig, SpotOutcome, Stream};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn push_allocates_nothing() {
    let mut sim = hsa_plant::Simulation::default();
    sim.config.duration = 120.0;
    sim.config.noise_std = 2e-4;
    sim.config.seed = Some(3);
    let run = sim.run().unwrap();
    let model = AssessorConfig::default()
        .fit(&run.r, &run.y)
        .unwrap()
        .assessor;
    // a diagnoser learnt from the run's own spots (all of them): the stream
    // names every spot, and still allocates nothing
    let training = model.assess(&run.r, &run.y).unwrap();
    let deviation = training.deviation.as_ref().unwrap();
    let config = DiagnoserConfig {
        all_spots: true,
        ..Default::default()
    };
    let diagnoser = config
        .fit(
            model.health_feature_names(),
            &[Example {
                label: "healthy",
                deviation: deviation.view(),
                alarm: &vec![false; deviation.rows()],
            }],
        )
        .unwrap();
    let mut stream = Stream::with_diagnoser(&model, &diagnoser).unwrap();
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut assessed = 0;
    for (k, (r, y)) in run.r.iter().zip(&run.y).enumerate() {
        // a non-finite sample in spot 5 exercises the invalid path too
        let r = if k == 260 { f64::NAN } else { *r };
        if let Some(spot) = stream.push(r, *y) {
            assessed +=
                matches!(spot.outcome, SpotOutcome::Assessed { fault: Some(_), .. }) as usize;
        }
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(
        after - before,
        0,
        "{} allocations in {} pushes",
        after - before,
        run.r.len()
    );
    assert_eq!(assessed, 23);
}

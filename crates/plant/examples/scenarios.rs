//! Runs the paper's four tests and prints the peak tracking error, the peak
//! true position and the wall time of each 600 s run.
//!
//! `cargo run --release -p hsa-plant --example scenarios [-- DT]`

use std::time::Instant;

use hsa_plant::{Scenario, Simulation};

fn main() -> Result<(), hsa_plant::PlantError> {
    let dt: f64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("DT must be a number"))
        .unwrap_or(5e-5);
    println!("scenario   peak|r-y| mm  peak|x| mm  wall s  (dt = {dt} s, 600 s)");
    for scenario in Scenario::ALL {
        let mut sim = Simulation::scenario(scenario);
        sim.config.dt = dt;
        let start = Instant::now();
        let run = sim.run()?;
        let wall = start.elapsed().as_secs_f64();
        let peak_error = run
            .r
            .iter()
            .zip(&run.y)
            .map(|(r, y)| (r - y).abs())
            .fold(0.0, f64::max);
        let peak_x = run.x.iter().map(|x| x.abs()).fold(0.0, f64::max);
        println!(
            "{:<10} {:>12.4} {:>11.3} {:>7.2}",
            scenario.name(),
            1e3 * peak_error,
            1e3 * peak_x,
            wall
        );
    }
    Ok(())
}

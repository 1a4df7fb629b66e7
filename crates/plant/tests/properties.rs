//! The properties a correct plant shows (spec plant.md, last section).

use hsa_plant::{
    Fault, ParameterChange, PlantParams, Scenario, Simulation, SimulationConfig, State,
};

fn run(scenario: Scenario, duration: f64) -> hsa_plant::Run {
    let mut sim = Simulation::scenario(scenario);
    sim.config.duration = duration;
    sim.run().unwrap()
}

fn peak_abs(v: impl Iterator<Item = f64>) -> f64 {
    v.map(f64::abs).fold(0.0, f64::max)
}

#[test]
fn normal_tracking_error_peaks_near_two_millimetres() {
    let run = run(Scenario::Normal, 80.0);
    let peak = peak_abs(run.r.iter().zip(&run.y).map(|(r, y)| r - y));
    assert!((1.8e-3..2.3e-3).contains(&peak), "peak |r - y| = {peak}");
}

#[test]
fn sensor_fault_drives_the_piston_to_r_over_075() {
    let mut sim = Simulation::scenario(Scenario::Sensor);
    sim.faults[0].time = 1.0; // the same fault, early, to keep the test short
    sim.config.duration = 60.0;
    let run = sim.run().unwrap();
    let peak = peak_abs(run.x.iter().copied());
    assert!((peak - 0.1 / 0.75).abs() < 1e-3, "peak x = {peak}");
    assert!(peak < 0.15, "inside the stops");
    // the loop still tracks r on the measured signal
    let late = run.r.iter().zip(&run.y).skip(100);
    assert!(peak_abs(late.map(|(r, y)| r - y)) < 3e-3);
}

#[test]
fn end_stops_hold_against_an_unreachable_command() {
    let mut sim = Simulation {
        command: hsa_plant::Command::Sine {
            amplitude: 0.3,
            angular_frequency: 1.0,
        },
        ..Default::default()
    };
    sim.config.duration = 4.0;
    let run = sim.run().unwrap();
    let peak = peak_abs(run.x.iter().copied());
    assert!(peak <= 0.15, "{peak}");
    assert!(peak > 0.149, "the piston reaches the stop: {peak}");
}

/// A closed valve (Ka = 0), no friction: a pressure imbalance makes the
/// piston ring at the hydraulic natural frequency.
#[test]
fn rings_at_the_hydraulic_natural_frequency() {
    let params = PlantParams {
        amplifier_gain: 0.0,
        viscous_friction: 0.0,
        coulomb_friction: 0.0,
        stiction: 0.0,
        ..Default::default()
    };
    let mut initial = State::at_rest(&params);
    initial.pa += 1e5;
    initial.pb -= 1e5;
    let sim = Simulation {
        params: params.clone(),
        config: SimulationConfig {
            duration: 0.02,
            dt: 1e-6,
            sample_time: 1e-5,
            initial_state: Some(initial),
            ..Default::default()
        },
        ..Default::default()
    };
    let run = sim.run().unwrap();
    let mean = run.x.iter().sum::<f64>() / run.x.len() as f64;
    // upward zero crossings of x - mean, linearly interpolated
    let crossings: Vec<f64> = run
        .x
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[0] < mean && w[1] >= mean)
        .map(|(k, w)| run.t[k] + 1e-5 * (mean - w[0]) / (w[1] - w[0]))
        .collect();
    assert!(crossings.len() >= 8, "{}", crossings.len());
    let periods = (crossings.len() - 1) as f64;
    let omega = 2.0 * std::f64::consts::PI * periods / (crossings.last().unwrap() - crossings[0]);
    let expected = hsa_plant::cylinder::hydraulic_natural_frequency(&params, 0.0);
    assert!(
        (omega / expected - 1.0).abs() < 2e-3,
        "omega {omega} vs {expected}"
    );
}

fn max_deviation(u: &[f64], v: &[f64]) -> f64 {
    peak_abs(u.iter().zip(v).map(|(p, q)| p - q))
}

/// Fourth order of the integration: halving the step shrinks the deviation
/// from the half-step run about 16x. Shown on the hydraulics alone (closed
/// valve, viscous friction only, a pressure imbalance rings down), where the
/// ODE is smooth and nothing is held over a step.
#[test]
fn fourth_order_convergence_under_step_halving() {
    let params = PlantParams {
        amplifier_gain: 0.0,
        coulomb_friction: 0.0,
        stiction: 0.0,
        ..Default::default()
    };
    let mut initial = State::at_rest(&params);
    initial.pa += 5e5;
    let x_at = |dt: f64| {
        let sim = Simulation {
            params: params.clone(),
            config: SimulationConfig {
                duration: 0.004,
                dt,
                sample_time: 4e-5,
                initial_state: Some(initial),
                ..Default::default()
            },
            ..Default::default()
        };
        sim.run().unwrap().x
    };
    let (a, b, c) = (x_at(4e-5), x_at(2e-5), x_at(1e-5));
    let ratio = max_deviation(&a, &b) / max_deviation(&b, &c);
    assert!((14.0..18.5).contains(&ratio), "ratio {ratio}");
}

/// The closed loop holds the controller over each step (spec: "evaluated
/// once per integration step, at its start"): a one-step zero-order hold,
/// which is first order in dt. In a smooth stretch (from one state at 5 s,
/// the piston sliding one way) the deviation under step halving therefore
/// halves instead of shrinking 16x, but it is tiny: about 7e-9 m at 1e-4 s.
#[test]
fn held_controller_is_first_order_and_tiny() {
    let mut warm_up = Simulation::default();
    warm_up.config.duration = 5.1;
    warm_up.config.dt = 1e-4;
    let start = warm_up.run().unwrap().final_state;
    let y_at = |dt: f64| {
        let mut sim = Simulation::default();
        sim.config.start_time = 5.0;
        sim.config.initial_state = Some(start);
        sim.config.duration = 2.0;
        sim.config.dt = dt;
        sim.run().unwrap().y
    };
    let (a, b, c) = (y_at(4e-4), y_at(2e-4), y_at(1e-4));
    let ratio = max_deviation(&a, &b) / max_deviation(&b, &c);
    assert!((1.9..2.1).contains(&ratio), "ratio {ratio}");
    assert!(max_deviation(&b, &c) < 2e-8, "{}", max_deviation(&b, &c));
}

#[test]
fn leakage_fault_lowers_the_stiffness_of_the_loop() {
    // with a 1.2 mm clearance the axis lags further behind than normal
    let normal = run(Scenario::Normal, 40.0);
    let mut sim = Simulation {
        faults: vec![Fault {
            time: 0.0,
            change: ParameterChange {
                clearance: Some(1.2e-3),
                ..Default::default()
            },
        }],
        ..Default::default()
    };
    sim.config.duration = 40.0;
    let leaky = sim.run().unwrap();
    let err = |r: &hsa_plant::Run| peak_abs(r.r.iter().zip(&r.y).map(|(a, b)| a - b));
    assert!(
        err(&leaky) > 2.0 * err(&normal),
        "{} vs {}",
        err(&leaky),
        err(&normal)
    );
}

/// The loop in r and y sees only the product of the amplifier gain, the
/// valve's flow gain and the sensor gain: a fault that scales one of them
/// by 0.72 gives the same measured position whichever it is (what a
/// diagnoser of r and y alone cannot tell apart, docs/diagnosis.md). The
/// amplifier and the valve differ only in the command current; the sensor
/// moves the piston itself to r / 0.72, so its pressures differ.
#[test]
fn the_loop_sees_only_the_product_of_its_gains() {
    let normal = PlantParams::default();
    let scaled = |change: ParameterChange| {
        let mut sim = Simulation {
            faults: vec![Fault { time: 0.0, change }],
            ..Default::default()
        };
        sim.config.duration = 60.0;
        sim.run().unwrap()
    };
    let amplifier = scaled(ParameterChange {
        amplifier_gain: Some(0.72 * normal.amplifier_gain),
        ..Default::default()
    });
    let valve = scaled(ParameterChange {
        rated_flow: Some(0.72 * normal.rated_flow),
        ..Default::default()
    });
    let sensor = scaled(ParameterChange {
        sensor_gain: Some(0.72 * normal.sensor_gain),
        ..Default::default()
    });
    let healthy = run(Scenario::Normal, 60.0);
    let rms = |u: &[f64], v: &[f64]| {
        (u.iter().zip(v).map(|(a, b)| (a - b).powi(2)).sum::<f64>() / u.len() as f64).sqrt()
    };
    // the fault itself is plain to see in y ...
    let fault = rms(&valve.y, &healthy.y);
    assert!(fault > 1e-4, "{fault}");
    // ... and which gain it is, not at all (rounding) or barely
    assert!(max_deviation(&amplifier.y, &valve.y) < 1e-10);
    assert!(max_deviation(&amplifier.pa, &valve.pa) < 0.1); // Pa
    assert!(rms(&sensor.y, &valve.y) < 0.02 * fault);
    // the current tells the amplifier from the valve (Ka (r - y) with the
    // same y: 0.72 of the valve's), the pressures the sensor (its piston
    // runs to r / 0.72)
    let size = |u: &[f64]| rms(u, &vec![0.0; u.len()]);
    let ratio = size(&amplifier.current) / size(&valve.current);
    assert!((ratio - 0.72).abs() < 1e-9, "{ratio}");
    let pressure = rms(&sensor.pa, &valve.pa);
    assert!(pressure > 1e3, "{pressure} Pa");
    println!(
        "y: valve - normal {fault:.3e} m rms, sensor - valve {:.3e} m rms, amplifier - valve {:.1e} m max; \
         pa: sensor - valve {pressure:.0} Pa rms, amplifier - valve {:.1e} Pa max",
        rms(&sensor.y, &valve.y),
        max_deviation(&amplifier.y, &valve.y),
        max_deviation(&amplifier.pa, &valve.pa)
    );
}

//! The closed loop and its time base (spec "State", "Controller and
//! sensors", "Time base"): one RK4 step at a time, samples every
//! `sample_time`, faults applied on schedule, measurement noise on the
//! recorded position.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use crate::command::Command;
use crate::cylinder::{self, Cylinder};
use crate::error::{PlantError, Result, readable};
use crate::integrator::rk4_step;
use crate::load::{self, FrictionMode};
use crate::params::PlantParams;
use crate::scenario::{Fault, Scenario};
use crate::valve::{self, Valve, ValveSizing};

/// The six states of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Piston position, m (positive extends into chamber B).
    pub x: f64,
    /// Piston velocity, m/s.
    pub v: f64,
    /// Chamber A pressure, Pa.
    pub pa: f64,
    /// Chamber B pressure, Pa.
    pub pb: f64,
    /// Spool position as a fraction of full opening, -1..1.
    pub xs: f64,
    /// Spool velocity, 1/s.
    pub vs: f64,
}

impl State {
    /// Names of the states in array order.
    pub const NAMES: [&'static str; 6] = ["x", "v", "pa", "pb", "xs", "vs"];

    /// The spec's initial state: at rest, both chambers at ps/2.
    pub fn at_rest(p: &PlantParams) -> Self {
        Self::from_array([
            0.0,
            0.0,
            0.5 * p.supply_pressure,
            0.5 * p.supply_pressure,
            0.0,
            0.0,
        ])
    }

    /// `[x, v, pa, pb, xs, vs]`.
    pub fn to_array(self) -> [f64; 6] {
        [self.x, self.v, self.pa, self.pb, self.xs, self.vs]
    }

    /// From `[x, v, pa, pb, xs, vs]`.
    pub fn from_array(a: [f64; 6]) -> Self {
        let [x, v, pa, pb, xs, vs] = a;
        Self {
            x,
            v,
            pa,
            pb,
            xs,
            vs,
        }
    }

    /// The name of the first non-finite state, if any.
    pub fn first_non_finite(&self) -> Option<&'static str> {
        let a = self.to_array();
        (0..6).find(|&i| !a[i].is_finite()).map(|i| Self::NAMES[i])
    }
}

/// Bounds no physical state of a plant comes near; a state beyond them
/// means the integration diverged (a step too large for the dynamics).
#[derive(Debug, Clone, Copy)]
struct PhysicalRange {
    /// |pA|, |pB| below 100 x the largest pressure of the parameters.
    pressure: f64,
    /// |v| below 1000 m/s (beyond the speed of sound in oil).
    velocity: f64,
    /// |vs| below 1000 x the valve's angular frequency (full strokes per
    /// second).
    spool_velocity: f64,
}

impl PhysicalRange {
    fn of(p: &PlantParams) -> Self {
        Self {
            pressure: 100.0 * p.supply_pressure.max(p.rated_pressure_drop),
            velocity: 1000.0,
            spool_velocity: 1000.0 * 2.0 * std::f64::consts::PI * p.valve_natural_frequency,
        }
    }

    /// The first state outside the range (or non-finite), with its value.
    fn violated_by(&self, s: &State) -> Option<(&'static str, f64)> {
        let checks = [
            ("pa", s.pa, self.pressure),
            ("pb", s.pb, self.pressure),
            ("v", s.v, self.velocity),
            ("vs", s.vs, self.spool_velocity),
        ];
        checks
            .into_iter()
            .find(|(_, value, limit)| value.abs() > *limit)
            .map(|(name, value, _)| (name, value))
    }
}

/// The plant with the constants derived from its parameters (computed
/// once: the integrator evaluates the derivative four times a step).
#[derive(Debug, Clone)]
pub struct Plant {
    params: PlantParams,
    valve: Valve,
    cylinder: Cylinder,
    area: f64,
}

impl Plant {
    /// Validates the parameters and sizes the valve.
    pub fn new(params: PlantParams) -> Result<Self> {
        params.validate()?;
        let valve = Valve::new(&params)?;
        let cylinder = Cylinder::new(&params);
        Ok(Self {
            area: cylinder.area,
            params,
            valve,
            cylinder,
        })
    }

    /// The parameters in force.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }

    /// The valve's edge geometry.
    pub fn sizing(&self) -> &ValveSizing {
        &self.valve.sizing
    }

    /// Measured position `y = Ks x + offset`, m (Table 5).
    pub fn measured_position(&self, s: &State) -> f64 {
        self.params.sensor_gain * s.x + self.params.sensor_offset
    }

    /// Measured force `F = Kfs (pA - pB) A`, N (Table 6).
    pub fn measured_force(&self, s: &State) -> f64 {
        self.params.force_sensor_gain * (s.pa - s.pb) * self.area
    }

    /// Command current `i = Ka (r - y) - Kf F`, mA.
    pub fn current(&self, r: f64, s: &State) -> f64 {
        self.params.amplifier_gain * (r - self.measured_position(s))
            - self.params.force_feedback_gain * self.measured_force(s)
    }

    /// State derivative with the current and friction mode held.
    #[inline(always)]
    fn derivative(&self, s: &[f64; 6], current: f64, mode: FrictionMode) -> [f64; 6] {
        let p = &self.params;
        let [x, v, pa, pb, xs, vs] = *s;
        let (qa, qb) = self.valve.chamber_flows(xs, pa, pb);
        let ql = self.cylinder.leakage_flow(pa - pb);
        let (dpa, dpb) = self.cylinder.pressure_rates(x, v, qa, qb, ql);
        let fh = load::driving_force(p, self.area, v, pa, pb);
        [
            v,
            mode.acceleration(p, v, fh),
            dpa,
            dpb,
            vs,
            self.valve.spool_acceleration(current, xs, vs),
        ]
    }

    /// One integration step from `s` at time `t` over `dt` with command `r`:
    /// controller and friction mode evaluated once at the start and held,
    /// classic RK4, then the spool and stroke end stops. The four stages
    /// are inlined into the step (as a call each they cost a fifth of the
    /// run: issue 10).
    pub fn step(&self, s: &State, t: f64, dt: f64, r: f64) -> State {
        let current = self.current(r, s);
        let fh = load::driving_force(&self.params, self.area, s.v, s.pa, s.pb);
        let mode = FrictionMode::decide(&self.params, s.v, fh);
        let next = rk4_step(
            #[inline(always)]
            |_, y| self.derivative(y, current, mode),
            t,
            &s.to_array(),
            dt,
        );
        let mut next = State::from_array(next);
        valve::limit_spool(&mut next.xs, &mut next.vs);
        load::limit_stroke(&self.params, &mut next.x, &mut next.v);
        next
    }

    /// Hydraulic natural frequency at position x, rad/s.
    pub fn hydraulic_natural_frequency(&self, x: f64) -> f64 {
        cylinder::hydraulic_natural_frequency(&self.params, x)
    }
}

/// Time base, noise and starting point of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimulationConfig {
    /// Length of the record, s: `duration / sample_time` samples.
    pub duration: f64,
    /// Integration step, s; must divide `sample_time`.
    pub dt: f64,
    /// Sample time of the record, s (the paper's "sampling rate of 10").
    pub sample_time: f64,
    /// Standard deviation of the Gaussian noise added to the recorded y, m.
    pub noise_std: f64,
    /// Seed of the noise generator; `None` draws one from the OS.
    pub seed: Option<u64>,
    /// Time of the first sample, s; a multiple of `dt`. Faults scheduled
    /// before the first step are in force from the start.
    pub start_time: f64,
    /// Initial state; `None` is [`State::at_rest`].
    pub initial_state: Option<State>,
}

impl Default for SimulationConfig {
    fn default() -> Self {
        Self {
            duration: 600.0,
            dt: 5e-5,
            sample_time: 0.1,
            noise_std: 0.0,
            seed: None,
            start_time: 0.0,
            initial_state: None,
        }
    }
}

/// The integer counts a run is made of.
struct TimeBase {
    samples: usize,
    steps_per_sample: u64,
    first_step: u64,
}

/// Most integration steps in one run (about 20 minutes of computing at 10
/// million steps a second; the paper's 600 s run takes 1.2e7).
pub const MAX_STEPS: u64 = 10_000_000_000;
/// Most samples in one run (six signals of this length take 4.8 GB).
pub const MAX_SAMPLES: usize = 100_000_000;
/// Step indices stay below 2^53, where `n * dt` is exact.
const MAX_STEP_INDEX: f64 = 9_007_199_254_740_992.0;

fn multiple_of(name: &str, value: f64, unit: f64, unit_name: &str) -> Result<u64> {
    let n = (value / unit).round();
    if n.is_nan() || n >= MAX_STEP_INDEX {
        return Err(PlantError::invalid(
            name,
            value,
            "is too large for the time base (more than 2^53 steps)",
        ));
    }
    if (n * unit - value).abs() > 1e-9 * unit.max(value.abs()) {
        let reason = match unit_name {
            "dt" => "must be a whole multiple of dt",
            _ => "must be a whole multiple of sample_time",
        };
        return Err(PlantError::invalid(name, value, reason));
    }
    Ok(n as u64)
}

impl SimulationConfig {
    fn time_base(&self) -> Result<TimeBase> {
        for (name, value) in [
            ("duration", self.duration),
            ("dt", self.dt),
            ("sample_time", self.sample_time),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(PlantError::invalid(
                    name,
                    value,
                    "must be positive and finite",
                ));
            }
        }
        if !(self.noise_std.is_finite() && self.noise_std >= 0.0) {
            return Err(PlantError::invalid(
                "noise_std",
                self.noise_std,
                "must be finite and not negative",
            ));
        }
        if !(self.start_time.is_finite() && self.start_time >= 0.0) {
            return Err(PlantError::invalid(
                "start_time",
                self.start_time,
                "must be finite and not negative",
            ));
        }
        if let Some(name) = self.initial_state.and_then(|s| s.first_non_finite()) {
            return Err(PlantError::invalid(
                format!("initial_state.{name}"),
                f64::NAN,
                "must be finite",
            ));
        }
        if self.sample_time < self.dt {
            return Err(PlantError::invalid(
                "sample_time",
                self.sample_time,
                "must be at least dt (one integration step per sample or more)",
            ));
        }
        if self.sample_time / self.dt > MAX_STEPS as f64 {
            return Err(PlantError::invalid(
                "dt",
                self.dt,
                "is too small: sample_time / dt gives more than 1e10 integration steps per sample",
            ));
        }
        if self.duration / self.sample_time > MAX_SAMPLES as f64 {
            return Err(PlantError::invalid(
                "duration",
                self.duration,
                "gives more than 100 million samples (duration / sample_time)",
            ));
        }
        let steps_per_sample = multiple_of("sample_time", self.sample_time, self.dt, "dt")?;
        // shorter than a sample is said so, not "not a whole multiple"
        let samples = if self.duration < self.sample_time * (1.0 - 1e-9) {
            0
        } else {
            multiple_of("duration", self.duration, self.sample_time, "sample_time")?
        };
        let first_step = multiple_of("start_time", self.start_time, self.dt, "dt")?;
        if samples == 0 {
            return Err(PlantError::invalid(
                "duration",
                self.duration,
                "is shorter than one sample_time: the run would have no sample",
            ));
        }
        if samples > MAX_SAMPLES as u64 {
            return Err(PlantError::invalid(
                "duration",
                self.duration,
                "gives more than 100 million samples (duration / sample_time)",
            ));
        }
        let steps = samples.saturating_mul(steps_per_sample);
        if steps > MAX_STEPS {
            return Err(PlantError::invalid(
                "dt",
                self.dt,
                "gives more than 1e10 integration steps (duration / dt): use a larger step or a shorter run",
            ));
        }
        if (first_step + steps) as f64 >= MAX_STEP_INDEX {
            return Err(PlantError::invalid(
                "start_time",
                self.start_time,
                "is too large: step times past 2^53 steps lose precision",
            ));
        }
        Ok(TimeBase {
            steps_per_sample,
            samples: samples as usize,
            first_step,
        })
    }
}

/// A given initial state must be one the plant can be in: the piston
/// within its stroke, the spool within its travel, the pressures and
/// velocities within the physical range.
fn check_initial_state(state: &State, p: &PlantParams) -> Result<()> {
    if state.x.abs() > p.stroke_limit {
        return Err(PlantError::invalid(
            "initial_state.x",
            state.x,
            "must be within the stroke (|x| <= stroke_limit)",
        ));
    }
    if state.xs.abs() > 1.0 {
        return Err(PlantError::invalid(
            "initial_state.xs",
            state.xs,
            "must be within the spool's travel [-1, 1]",
        ));
    }
    if let Some((name, value)) = PhysicalRange::of(p).violated_by(state) {
        return Err(PlantError::invalid(
            format!("initial_state.{name}"),
            value,
            "is outside the physical range (100 times the supply pressure, 1000 m/s)",
        ));
    }
    Ok(())
}

/// An error if the state is non-finite or outside the physical range,
/// naming the parameters of `plant` far from the paper's as suspects.
fn check_state(
    state: &State,
    range: &PhysicalRange,
    plant: &Plant,
    time: f64,
    dt: f64,
) -> Result<()> {
    let suspect = || match plant.params().far_from_default() {
        Some(names) => format!(", or check {names}"),
        None => String::new(),
    };
    if let Some(name) = state.first_non_finite() {
        return Err(PlantError::NonFinite {
            time,
            dt,
            state: name,
            suspect: suspect(),
        });
    }
    if let Some((name, value)) = range.violated_by(state) {
        return Err(PlantError::Diverged {
            time,
            dt,
            state: name,
            value,
            suspect: suspect(),
        });
    }
    Ok(())
}

/// Integration steps between two calls of the monitor within a sample.
const STEPS_PER_BEAT: u64 = 4096;

/// An empty record for `n` samples; an error instead of an abort when
/// memory runs out.
fn record(n: usize) -> Result<Vec<f64>> {
    let mut v = Vec::new();
    v.try_reserve_exact(n).map_err(|_| {
        PlantError::invalid(
            "duration",
            n as f64,
            "samples do not fit in memory (duration / sample_time)",
        )
    })?;
    Ok(v)
}

/// A recorded run: one entry per sample.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Run {
    /// Sample times, s.
    pub t: Vec<f64>,
    /// Command r, m.
    pub r: Vec<f64>,
    /// Measured position y (with measurement noise, if any), m.
    pub y: Vec<f64>,
    /// True piston position x, m.
    pub x: Vec<f64>,
    /// Measured force F, N.
    pub force: Vec<f64>,
    /// Command current i, mA.
    pub current: Vec<f64>,
    /// Chamber pressures pA and pB, Pa (as measured by ideal transducers:
    /// an extra channel for the assessment, `aux=["pa", "pb"]`).
    pub pa: Vec<f64>,
    pub pb: Vec<f64>,
    /// The full state at the last sample (to resume a run).
    pub final_state: State,
}

/// How far a run has got, reported once per sample and every few thousand
/// integration steps in between.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Samples recorded so far.
    pub samples_done: usize,
    /// Samples in the whole run.
    pub samples_total: usize,
    /// Time of the last recorded sample, s.
    pub time: f64,
}

/// A complete simulation set-up: plant parameters, fault schedule, command
/// and time base.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Simulation {
    /// Parameters before any fault.
    pub params: PlantParams,
    /// Fault schedule (any order; applied in time order, ties in list order).
    pub faults: Vec<Fault>,
    /// Position command.
    pub command: Command,
    /// Time base, noise and start.
    pub config: SimulationConfig,
}

/// Runs many simulations in parallel (rayon), each exactly as
/// [`Simulation::run`] would; setting `cancel` stops them all (each ends
/// with [`PlantError::Cancelled`]). The results are in the order of
/// `simulations`.
///
/// Each thread takes the next run in order when it is free
/// (`par_bridge`), not a fixed half of the list: runs differ in length (a
/// leakage run takes 1.6 times a sensor run), and halves split by
/// position leave one thread with the longer half (issue 10: 8.0 s against
/// 7.5 s for the 8 runs of `benchmarks/compare.py` on 2 cores).
pub fn run_many(simulations: &[Simulation], cancel: &AtomicBool) -> Vec<Result<Run>> {
    use rayon::prelude::*;
    let mut runs: Vec<(usize, Result<Run>)> = simulations
        .iter()
        .enumerate()
        .par_bridge()
        .map(|(i, simulation)| {
            let run = simulation.run_with(|_| {
                if cancel.load(Ordering::Relaxed) {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
            (i, run)
        })
        .collect();
    runs.sort_unstable_by_key(|(i, _)| *i);
    runs.into_iter().map(|(_, run)| run).collect()
}

/// First integration step n with `n * dt >= time`, exactly in floating
/// point; `None` past every step a run can have.
fn first_step_at_or_after(time: f64, dt: f64) -> Option<u64> {
    let steps = (time / dt).ceil().max(0.0);
    if steps.is_nan() || steps >= MAX_STEP_INDEX {
        return None;
    }
    let mut n = steps as u64;
    while n > 0 && (n - 1) as f64 * dt >= time {
        n -= 1;
    }
    while (n as f64) * dt < time {
        n += 1;
    }
    Some(n)
}

impl Simulation {
    /// One of the paper's tests with the default parameters and time base.
    pub fn scenario(scenario: Scenario) -> Self {
        Self {
            faults: scenario.faults(),
            ..Self::default()
        }
    }

    /// Runs the simulation.
    pub fn run(&self) -> Result<Run> {
        self.run_with(|_| ControlFlow::Continue(()))
    }

    /// Runs the simulation, calling `monitor` after every sample; a
    /// `Break` stops the run with [`PlantError::Cancelled`].
    pub fn run_with(&self, mut monitor: impl FnMut(Progress) -> ControlFlow<()>) -> Result<Run> {
        let cfg = &self.config;
        let base = cfg.time_base()?;
        self.command.validate()?;
        let dt = cfg.dt;

        // Fault schedule as (step, plant after the change), validated up front.
        let mut faults: Vec<&Fault> = self.faults.iter().collect();
        faults.sort_by(|a, b| a.time.total_cmp(&b.time));
        let mut params = self.params.clone();
        let mut plant = Plant::new(params.clone())?;
        if let Some(initial) = &cfg.initial_state {
            check_initial_state(initial, plant.params())?;
        }
        let mut schedule = Vec::with_capacity(faults.len());
        for fault in faults {
            if !(fault.time.is_finite() && fault.time >= 0.0) {
                return Err(PlantError::invalid(
                    "fault time",
                    fault.time,
                    "must be finite and not negative",
                ));
            }
            fault.change.apply_to(&mut params);
            let changed = Plant::new(params.clone()).map_err(|e| match e {
                PlantError::InvalidParameter {
                    name,
                    value,
                    reason,
                } => PlantError::InvalidParameter {
                    name: format!("{name} (fault at {} s)", readable(fault.time)),
                    value,
                    reason,
                },
                other => other,
            })?;
            match first_step_at_or_after(fault.time, dt) {
                Some(step) if step < base.first_step => plant = changed,
                Some(step) => schedule.push((step, changed)),
                None => {} // beyond any run: never applies
            }
        }
        let mut schedule = schedule.into_iter().peekable();

        let mut noise = if cfg.noise_std > 0.0 {
            let seed = cfg.seed.unwrap_or_else(rand::random);
            let normal = Normal::new(0.0, cfg.noise_std)
                .map_err(|_| PlantError::invalid("noise_std", cfg.noise_std, "invalid"))?;
            Some((Pcg64Mcg::seed_from_u64(seed), normal))
        } else {
            None
        };

        let n = base.samples;
        let mut run = Run {
            t: record(n)?,
            r: record(n)?,
            y: record(n)?,
            x: record(n)?,
            force: record(n)?,
            current: record(n)?,
            pa: record(n)?,
            pb: record(n)?,
            final_state: cfg
                .initial_state
                .unwrap_or_else(|| State::at_rest(plant.params())),
        };
        let mut state = run.final_state;
        let mut step = base.first_step;
        let mut range = PhysicalRange::of(plant.params());
        for k in 0..n {
            // Record sample k with the parameters in force before this step.
            let t = step as f64 * dt;
            let r = self.command.at(t);
            let y = plant.measured_position(&state);
            run.t.push(t);
            run.r.push(r);
            let measured = match noise.as_mut() {
                Some((rng, normal)) => y + normal.sample(rng),
                None => y,
            };
            if !measured.is_finite() && y.is_finite() {
                return Err(PlantError::invalid(
                    "noise_std",
                    cfg.noise_std,
                    "is so large that the recorded y overflows",
                ));
            }
            run.y.push(measured);
            run.x.push(state.x);
            run.force.push(plant.measured_force(&state));
            run.current.push(plant.current(r, &state));
            run.pa.push(state.pa);
            run.pb.push(state.pb);
            let progress = Progress {
                samples_done: k + 1,
                samples_total: n,
                time: t,
            };
            if monitor(progress).is_break() {
                return Err(PlantError::Cancelled { time: t });
            }
            if k + 1 == n {
                break;
            }
            for within in 1..=base.steps_per_sample {
                // peek, not next_if: that moves the plant out and back each step
                while schedule.peek().is_some_and(|(at, _)| *at <= step) {
                    if let Some((_, changed)) = schedule.next() {
                        plant = changed;
                        range = PhysicalRange::of(plant.params());
                    }
                }
                let time = step as f64 * dt;
                state = plant.step(&state, time, dt, self.command.at(time));
                step += 1;
                if within % STEPS_PER_BEAT == 0 {
                    check_state(&state, &range, &plant, step as f64 * dt, dt)?;
                    if monitor(progress).is_break() {
                        return Err(PlantError::Cancelled { time });
                    }
                }
            }
            // a diverging state stays non-finite or out of range: checking
            // once per sample (and beat) finds it, at that sample's time
            check_state(&state, &range, &plant, step as f64 * dt, dt)?;
        }
        run.final_state = state;
        Ok(run)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn short(duration: f64) -> Simulation {
        Simulation {
            config: SimulationConfig {
                duration,
                ..Default::default()
            },
            ..Default::default()
        }
    }

    #[test]
    fn sample_count_and_times() {
        let run = short(2.0).run().unwrap();
        assert_eq!(run.t.len(), 20);
        assert_eq!(run.t[0], 0.0);
        assert!((run.t[19] - 1.9).abs() < 1e-12);
        assert_eq!(run.x[0], 0.0);
    }

    #[test]
    fn step_must_divide_sample_time() {
        let mut sim = short(1.0);
        sim.config.dt = 3e-5;
        let err = sim.run().unwrap_err().to_string();
        assert!(
            err.contains("sample_time") && err.contains("multiple of dt"),
            "{err}"
        );
    }

    #[test]
    fn a_run_of_no_sample_is_refused() {
        // 0.05 s of 0.1-s samples said "not a whole multiple of sample_time"
        for (duration, sample_time) in [(1e-12, None), (1.0, Some(1e10)), (0.05, Some(0.1))] {
            let mut sim = short(duration);
            if let Some(t) = sample_time {
                (sim.config.sample_time, sim.config.dt) = (t, t);
            }
            let err = sim.run().unwrap_err().to_string();
            assert!(
                err.contains("duration") && err.contains("no sample"),
                "{err}"
            );
        }
    }

    #[test]
    fn negative_duration_is_named() {
        let err = short(-1.0).run().unwrap_err().to_string();
        assert!(err.contains("duration"), "{err}");
    }

    #[test]
    fn fault_step_is_exact() {
        assert_eq!(first_step_at_or_after(200.0, 5e-5), Some(4_000_000));
        assert_eq!(first_step_at_or_after(0.0, 5e-5), Some(0));
        assert_eq!(first_step_at_or_after(1e300, 5e-5), None);
        assert_eq!(first_step_at_or_after(1e15, 5e-5), None);
        let n = first_step_at_or_after(0.1, 3e-2).unwrap();
        assert!((n - 1) as f64 * 3e-2 < 0.1 && n as f64 * 3e-2 >= 0.1);
    }

    #[test]
    fn sample_at_fault_time_shows_old_parameters() {
        let mut sim = short(2.0);
        sim.faults = vec![Fault {
            time: 1.0,
            change: crate::ParameterChange {
                sensor_gain: Some(0.5),
                sensor_offset: Some(0.01),
                ..Default::default()
            },
        }];
        let run = sim.run().unwrap();
        assert_eq!(run.y[10], run.x[10], "sample at 1.0 s has the old gain");
        assert!((run.y[11] - (0.5 * run.x[11] + 0.01)).abs() < 1e-15);
    }

    #[test]
    fn resume_is_bit_identical() {
        let whole = short(2.0).run().unwrap();
        let first = short(1.0).run().unwrap();
        let mut rest = short(1.1);
        rest.config.start_time = 0.9;
        rest.config.initial_state = Some(first.final_state);
        let rest = rest.run().unwrap();
        assert_eq!(rest.x[..], whole.x[9..]);
        assert_eq!(rest.current[..], whole.current[9..]);
    }

    #[test]
    fn noise_is_seeded_and_only_on_y() {
        let mut sim = short(1.0);
        sim.config.noise_std = 2e-4;
        sim.config.seed = Some(7);
        let a = sim.run().unwrap();
        let b = sim.run().unwrap();
        assert_eq!(a.y, b.y);
        let clean = short(1.0).run().unwrap();
        assert_eq!(a.x, clean.x, "the loop sees the clean sensor");
        let rms =
            (a.y.iter()
                .zip(&a.x)
                .map(|(y, x)| (y - x).powi(2))
                .sum::<f64>()
                / 10.0)
                .sqrt();
        assert!(rms > 5e-5 && rms < 5e-4, "{rms}");
    }

    #[test]
    fn an_initial_state_outside_the_stroke_is_an_error() {
        let mut sim = short(1.0);
        let rest = State::at_rest(&sim.params);
        for (state, words) in [
            (State { x: 0.2, ..rest }, ["initial_state.x", "stroke"]),
            (State { xs: 1.5, ..rest }, ["initial_state.xs", "travel"]),
            (
                State { pa: 1e12, ..rest },
                ["initial_state.pa", "physical range"],
            ),
        ] {
            sim.config.initial_state = Some(state);
            let err = sim.run().unwrap_err().to_string();
            assert!(words.iter().all(|w| err.contains(w)), "{err}");
        }
        sim.config.initial_state = Some(State { x: 0.1, ..rest });
        assert!(sim.run().is_ok());
    }

    #[test]
    fn divergence_names_a_parameter_far_from_the_papers() {
        let mut sim = short(1.0);
        sim.params.force_sensor_gain = 1e308;
        let err = sim.run().unwrap_err().to_string();
        assert!(err.contains("force_sensor_gain = 1e308"), "{err}");
        // at the paper's parameters a too-large step names none
        let mut sim = short(1.0);
        sim.config.dt = 1e-2;
        let err = sim.run().unwrap_err().to_string();
        assert!(!err.contains("or check"), "{err}");
    }

    #[test]
    fn divergence_is_an_error_with_time() {
        let mut sim = short(1.0);
        sim.config.dt = 1e-2; // far beyond the valve's stability limit
        let err = sim.run().unwrap_err();
        match err {
            PlantError::NonFinite { time, dt, .. } | PlantError::Diverged { time, dt, .. } => {
                assert!(time > 0.0 && time <= 1.0);
                assert_eq!(dt, 1e-2);
            }
            other => panic!("{other}"),
        }
    }

    #[test]
    fn a_finite_but_unphysical_state_is_divergence() {
        // a 1e12 Hz valve at dt = 5e-5: RK4 is unstable, the states grow
        // without becoming non-finite for a while
        let mut sim = short(1.0);
        sim.params.valve_natural_frequency = 1e12;
        assert!(matches!(sim.run(), Err(PlantError::Diverged { .. })));
        let mut sim = short(10.0);
        sim.config.dt = 0.1;
        let err = sim.run().unwrap_err();
        assert!(
            matches!(
                err,
                PlantError::Diverged { .. } | PlantError::NonFinite { .. }
            ),
            "{err}"
        );
    }

    #[test]
    fn runs_too_long_for_the_time_base_are_errors_before_any_work() {
        for (duration, dt, start) in [(1e9, 5e-5, 0.0), (1e300, 5e-5, 0.0), (100.0, 1e-9, 0.0)] {
            let mut sim = short(duration);
            sim.config.dt = dt;
            sim.config.start_time = start;
            let err = sim.run().unwrap_err();
            assert!(matches!(err, PlantError::InvalidParameter { .. }), "{err}");
        }
        let mut sim = short(1.0);
        sim.config.dt = 1e-300;
        assert!(sim.run().unwrap_err().to_string().contains("dt"));
        let mut sim = short(1.0);
        sim.config.start_time = 1e15;
        assert!(sim.run().unwrap_err().to_string().contains("start_time"));
    }

    #[test]
    fn a_fault_beyond_the_run_never_applies() {
        let mut sim = short(1.0);
        sim.faults = vec![Fault {
            time: 1e300,
            change: crate::ParameterChange {
                sensor_gain: Some(0.5),
                ..Default::default()
            },
        }];
        let run = sim.run().unwrap();
        assert_eq!(run.y, short(1.0).run().unwrap().y);
    }

    #[test]
    fn the_monitor_is_called_within_long_samples() {
        // 0.1 s samples at dt = 1e-6: 100 000 steps between the two samples
        let mut sim = short(0.2);
        sim.config.dt = 1e-6;
        let mut calls = 0;
        sim.run_with(|_| {
            calls += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
        assert!(calls >= 100_000 / STEPS_PER_BEAT as usize, "{calls}");
    }

    #[test]
    fn many_runs_are_each_the_single_run() {
        let mut a = short(1.0);
        a.config.noise_std = 1e-4;
        a.config.seed = Some(3);
        let mut b = short(2.0);
        b.faults = Scenario::Sensor.faults();
        b.faults[0].time = 0.5;
        let many = run_many(&[a.clone(), b.clone()], &AtomicBool::new(false));
        assert_eq!(many[0].as_ref().unwrap(), &a.run().unwrap());
        assert_eq!(many[1].as_ref().unwrap(), &b.run().unwrap());
        // more runs than threads, the later ones shorter (they finish
        // first): the results still come in the order of the list
        let list: Vec<Simulation> = [1.0, 0.6, 0.9, 0.2, 0.5, 0.1]
            .iter()
            .map(|&d| short(d))
            .collect();
        let many = run_many(&list, &AtomicBool::new(false));
        assert_eq!(many.len(), list.len());
        for (run, simulation) in many.iter().zip(&list) {
            assert_eq!(run.as_ref().unwrap(), &simulation.run().unwrap());
        }
        let cancelled = run_many(&[a], &AtomicBool::new(true));
        assert!(matches!(cancelled[0], Err(PlantError::Cancelled { .. })));
    }

    #[test]
    fn monitor_can_cancel() {
        let err = short(5.0)
            .run_with(|p| {
                if p.samples_done == 3 {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            })
            .unwrap_err();
        assert!(matches!(err, PlantError::Cancelled { .. }));
    }

    #[test]
    fn invalid_fault_names_the_fault() {
        let mut sim = short(1.0);
        sim.faults = vec![Fault {
            time: 0.5,
            change: crate::ParameterChange {
                supply_pressure: Some(-1.0),
                ..Default::default()
            },
        }];
        let err = sim.run().unwrap_err().to_string();
        assert!(err.contains("supply_pressure (fault at 0.5 s)"), "{err}");
    }
}

//! Bindings of `hsa-plant`: parameters, faults, commands, runs, `simulate`.

use hsa_plant::{
    Command, Fault, Interpolation, ParameterChange, PlantParams, Scenario, Simulation,
    SimulationConfig, State,
};
use indicatif::{ProgressBar, ProgressStyle};
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use crate::convert::{real, real_or, seed as seed_value, signal};
use crate::errors::{ParameterError, SignalCheck, guard, plant_error};
use crate::settings::{to_dict, to_map, with_overrides};

/// Plant parameters (SI units, currents in mA); every keyword is a field of
/// the Rust `PlantParams`, defaults are the paper's values.
#[pyclass(frozen, module = "hsa._core", name = "PlantParams")]
#[derive(Clone)]
pub struct PyPlantParams(pub PlantParams);

#[pymethods]
impl PyPlantParams {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let params = with_overrides("PlantParams", &PlantParams::default(), kwargs)?;
        params.validate().map_err(plant_error)?;
        Ok(Self(params))
    }

    /// A copy with some fields changed.
    #[pyo3(signature = (**changes))]
    fn replace(&self, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let params = with_overrides("PlantParams", &self.0, changes)?;
        params.validate().map_err(plant_error)?;
        Ok(Self(params))
    }

    /// All fields as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        to_dict(py, &self.0)
    }

    fn __getattr__(&self, name: &str) -> PyResult<f64> {
        to_map(&self.0)
            .get(name)
            .and_then(|v| v.as_f64())
            .ok_or_else(|| {
                pyo3::exceptions::PyAttributeError::new_err(format!(
                    "PlantParams has no field `{name}`"
                ))
            })
    }

    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((PyTuple::empty(py), to_dict(py, &self.0)?))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.0 == other.0
    }

    fn __repr__(&self) -> String {
        let fields: Vec<String> = to_map(&self.0)
            .into_iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        format!("PlantParams({})", fields.join(", "))
    }
}

/// A parameter change injected at `time` (s): `Fault(time=200.0, sensor_gain=0.75)`.
#[pyclass(frozen, module = "hsa._core", name = "Fault")]
#[derive(Clone)]
pub struct PyFault(pub Fault);

#[pymethods]
impl PyFault {
    #[new]
    #[pyo3(signature = (time, **changes))]
    fn new(time: &Bound<'_, PyAny>, changes: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let time = real(time, "Fault: time")?;
        if !(time.is_finite() && time >= 0.0) {
            return Err(ParameterError::new_err(format!(
                "Fault: time must be finite and not negative, got {time}"
            )));
        }
        let change: ParameterChange =
            with_overrides("Fault", &ParameterChange::default(), changes)?;
        if change.is_empty() {
            return Err(ParameterError::new_err(
                "Fault: give at least one parameter to change, e.g. Fault(time=100.0, clearance=1e-3)",
            ));
        }
        Ok(Self(Fault { time, change }))
    }

    /// Injection time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.0.time
    }

    /// The parameters it sets.
    #[getter]
    fn changes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        to_dict(py, &self.0.change)
    }

    fn __getnewargs_ex__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyTuple>, Bound<'py, PyDict>)> {
        Ok((
            PyTuple::new(py, [self.0.time])?,
            to_dict(py, &self.0.change)?,
        ))
    }

    fn __eq__(&self, other: &Self) -> bool {
        self.0 == other.0
    }

    fn __repr__(&self) -> String {
        let changes: Vec<String> = to_map(&self.0.change)
            .into_iter()
            .filter(|(_, v)| !v.is_null())
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        format!("Fault(time={}, {})", self.0.time, changes.join(", "))
    }
}

/// A position command r(t), m.
#[pyclass(frozen, module = "hsa._core", name = "Command")]
#[derive(Clone)]
pub struct PyCommand(pub Command);

#[pymethods]
impl PyCommand {
    /// The paper's Eq. 18: r(t) = 0.1 sin(t / (2 pi)).
    #[staticmethod]
    fn paper() -> Self {
        Self(Command::paper())
    }

    /// amplitude * sin(angular_frequency * t), by default the paper's (Eq. 18).
    #[staticmethod]
    #[pyo3(signature = (amplitude = None, angular_frequency = None))]
    fn sine(
        amplitude: Option<&Bound<'_, PyAny>>,
        angular_frequency: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let command = Command::Sine {
            amplitude: real_or(amplitude, "amplitude", Command::PAPER_AMPLITUDE)?,
            angular_frequency: real_or(
                angular_frequency,
                "angular_frequency",
                Command::PAPER_ANGULAR_FREQUENCY,
            )?,
        };
        command.validate().map_err(plant_error)?;
        Ok(Self(command))
    }

    /// Samples at start_time + k * interval, read with "hold" or "linear".
    #[staticmethod]
    #[pyo3(signature = (values, interval, start_time = None, interpolation = None))]
    fn sampled(
        values: &Bound<'_, PyAny>,
        interval: &Bound<'_, PyAny>,
        start_time: Option<&Bound<'_, PyAny>>,
        interpolation: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let interval = real(interval, "interval")?;
        let start_time = real_or(start_time, "start_time", 0.0)?;
        let interpolation = match interpolation.map(|i| i.extract::<String>()) {
            None => Interpolation::Hold,
            Some(Ok(name)) if name == "hold" => Interpolation::Hold,
            Some(Ok(name)) if name == "linear" => Interpolation::Linear,
            _ => {
                return Err(ParameterError::new_err(format!(
                    "interpolation must be \"hold\" or \"linear\", got {}",
                    interpolation.map(|i| i.to_string()).unwrap_or_default()
                )));
            }
        };
        Command::sampled(
            signal(values, "values")?,
            start_time,
            interval,
            interpolation,
        )
        .map(Self)
        .map_err(plant_error)
    }

    /// The command at time t, m.
    fn at(&self, t: &Bound<'_, PyAny>) -> PyResult<f64> {
        let t = real(t, "t")?;
        if !t.is_finite() {
            return Err(ParameterError::new_err(format!(
                "Command.at: t must be finite, got {t}"
            )));
        }
        Ok(self.0.at(t))
    }

    fn __repr__(&self) -> String {
        match &self.0 {
            Command::Sine {
                amplitude,
                angular_frequency,
            } => format!(
                "Command.sine(amplitude={amplitude}, angular_frequency={angular_frequency})"
            ),
            Command::Sampled {
                values,
                interval,
                interpolation,
                ..
            } => format!(
                "Command.sampled(<{} values>, interval={interval}, interpolation={:?})",
                values.len(),
                interpolation
            ),
        }
    }
}

/// A recorded run: float64 arrays, one entry per sample (SI, current in mA).
#[pyclass(frozen, get_all, module = "hsa._core", name = "Run")]
pub struct PyRun {
    /// Sample times, s.
    t: Py<PyArray1<f64>>,
    /// Command, m.
    r: Py<PyArray1<f64>>,
    /// Measured position (with noise), m.
    y: Py<PyArray1<f64>>,
    /// True piston position, m.
    x: Py<PyArray1<f64>>,
    /// Measured force, N.
    force: Py<PyArray1<f64>>,
    /// Command current, mA.
    current: Py<PyArray1<f64>>,
    /// Chamber pressures, Pa.
    pa: Py<PyArray1<f64>>,
    pb: Py<PyArray1<f64>>,
    /// The state at the last sample, [x, v, pa, pb, xs, vs] (to resume).
    final_state: Py<PyArray1<f64>>,
}

#[pymethods]
impl PyRun {
    fn __len__(&self, py: Python<'_>) -> usize {
        self.t.bind(py).len().unwrap_or(0)
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        format!("Run(<{} samples>)", self.t.bind(py).len().unwrap_or(0))
    }
}

fn array(py: Python<'_>, v: Vec<f64>) -> Py<PyArray1<f64>> {
    v.into_pyarray(py).unbind()
}

fn command_from(py_command: &Bound<'_, PyAny>, config: &SimulationConfig) -> PyResult<Command> {
    if let Ok(command) = py_command.cast::<PyCommand>() {
        return Ok(command.get().0.clone());
    }
    let values = signal(py_command, "command").map_err(|err| {
        ParameterError::new_err(format!(
            "command must be an hsa.Command or a 1-D array of samples: {err}"
        ))
    })?;
    let samples = values.len();
    let command = Command::sampled(
        values,
        config.start_time,
        config.sample_time,
        Interpolation::Hold,
    )
    .map_err(plant_error)?;
    let needed = (config.duration / config.sample_time).round();
    if (samples as f64) < needed {
        return Err(ParameterError::new_err(format!(
            "the command has {samples} samples, the run {needed} ({} s of {} s samples): \
             give a sample per sample time, or an hsa.Command",
            config.duration, config.sample_time
        )));
    }
    Ok(command)
}

/// Simulates the closed-loop hydraulic servo axis of the paper (RK4 at a
/// fixed step, sampled every `sample_time`).
///
/// Parameters
/// ----------
/// scenario : "normal", "amplifier", "sensor", "leakage" or None
///     A test of the paper's Table 12 (its fault schedule), or None for no
///     scheduled fault: amplifier gain Ka 50 -> 30 mA/m at 200 s, sensor
///     gain Ks 1 -> 0.75 at 200 s, leakage clearance 1.0 / 1.1 / 1.2 mm at
///     150 / 300 / 450 s. A run that ends before its fault has none.
/// duration : float
///     Seconds to simulate (default 600).
/// dt : float
///     Integration step, s (default 5e-5).
/// sample_time : float
///     Recording interval, s (default 0.1); a whole number of steps.
/// noise_std : float
///     Standard deviation of the measurement noise added to the recorded y
///     only, m (default 0).
/// seed : int or None
///     Seed of the noise generator (None: from the operating system).
/// params : PlantParams or None
///     The plant's parameters, SI (default: the paper's values).
/// faults : list of Fault
///     Parameter changes at given times, added to the scenario's.
/// command : Command, array or None
///     The position command r, m (default: the paper's); an array holds
///     each value for one `sample_time` from `start_time`.
/// progress : bool
///     Show a progress bar on stderr.
/// start_time, initial_state
///     Resume a run: its end time and `final_state` ([x, v, pa, pb, xs, vs]).
///
/// Returns
/// -------
/// Run
///     t (s), r, y, x (m), force (N), current (mA), pa, pb (Pa), one entry per sample,
///     and `final_state`.
///
/// Raises
/// ------
/// ParameterError
///     A bad setting (named); too many steps for the time base.
/// IntegrationError
///     The state went non-finite or diverged (the time and a hint to use a
///     smaller `dt`).
///
/// The GIL is released; Ctrl-C stops the run.
///
/// Example
/// -------
/// >>> run = hsa.simulate("leakage", duration=200.0, noise_std=2e-4, seed=1)
/// >>> run.y.shape          # the leak from 150 s
/// (2000,)
#[pyfunction]
#[pyo3(signature = (
    scenario = None, *, duration = None, dt = None, sample_time = None, noise_std = None,
    seed = None, params = None, faults = None, command = None, progress = None,
    start_time = None, initial_state = None,
))]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyAny>>,
    duration: Option<&Bound<'_, PyAny>>,
    dt: Option<&Bound<'_, PyAny>>,
    sample_time: Option<&Bound<'_, PyAny>>,
    noise_std: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
    faults: Option<&Bound<'_, PyAny>>,
    command: Option<&Bound<'_, PyAny>>,
    progress: Option<&Bound<'_, PyAny>>,
    start_time: Option<&Bound<'_, PyAny>>,
    initial_state: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyRun> {
    let simulation = simulation_from(
        scenario,
        duration,
        dt,
        sample_time,
        noise_std,
        seed,
        params,
        faults,
        command,
        start_time,
        initial_state,
    )?;
    let progress = crate::convert::flag(progress, "progress", false)?;
    let (result, interrupt) = py.detach(|| {
        let mut interrupt = None;
        let result = guard(|| Ok(run_interruptible(&simulation, progress, &mut interrupt)));
        (result, interrupt)
    });
    if let Some(err) = interrupt {
        return Err(err);
    }
    let run = result?.map_err(plant_error)?;
    Ok(PyRun::from_run(py, run))
}

impl PyRun {
    fn from_run(py: Python<'_>, run: hsa_plant::Run) -> Self {
        Self {
            t: array(py, run.t),
            r: array(py, run.r),
            y: array(py, run.y),
            x: array(py, run.x),
            force: array(py, run.force),
            current: array(py, run.current),
            pa: array(py, run.pa),
            pb: array(py, run.pb),
            final_state: array(py, run.final_state.to_array().to_vec()),
        }
    }
}

/// The keyword arguments of `simulate` a spec of `simulate_many` may hold.
const SPEC_KEYS: [&str; 12] = [
    "scenario",
    "duration",
    "dt",
    "sample_time",
    "noise_std",
    "seed",
    "params",
    "faults",
    "command",
    "progress",
    "start_time",
    "initial_state",
];

/// Runs many simulations in parallel, the GIL released once; each spec is a
/// dict of `simulate`'s keyword arguments. Ctrl-C stops them all.
#[pyfunction]
pub fn simulate_many(py: Python<'_>, specs: &Bound<'_, PyAny>) -> PyResult<Vec<PyRun>> {
    let bad =
        || ParameterError::new_err("specs must be a list of dicts of simulate's keyword arguments");
    let mut simulations = Vec::new();
    for (i, spec) in specs.try_iter().map_err(|_| bad())?.enumerate() {
        let spec = spec?;
        let spec = spec.cast::<PyDict>().map_err(|_| bad())?;
        for key in spec.keys() {
            let key: String = key.extract().map_err(|_| bad())?;
            if !SPEC_KEYS.contains(&key.as_str()) {
                return Err(ParameterError::new_err(format!(
                    "spec {i}: simulate has no argument `{key}`"
                )));
            }
        }
        let get = |name: &str| spec.get_item(name).ok().flatten();
        let simulation = simulation_from(
            get("scenario").as_ref(),
            get("duration").as_ref(),
            get("dt").as_ref(),
            get("sample_time").as_ref(),
            get("noise_std").as_ref(),
            get("seed").as_ref(),
            get("params").as_ref(),
            get("faults").as_ref(),
            get("command").as_ref(),
            get("start_time").as_ref(),
            get("initial_state").as_ref(),
        )
        .map_err(|err| prefixed(py, err, i))?;
        simulations.push(simulation);
    }
    let (results, interrupt) = py.detach(|| {
        let cancel = std::sync::atomic::AtomicBool::new(false);
        let mut signals = SignalCheck::default();
        std::thread::scope(|scope| {
            let work = scope.spawn(|| guard(|| Ok(hsa_plant::run_many(&simulations, &cancel))));
            while !work.is_finished() {
                std::thread::sleep(std::time::Duration::from_millis(20));
                if signals.check().is_break() {
                    cancel.store(true, std::sync::atomic::Ordering::Relaxed);
                }
            }
            let results = work.join().unwrap_or_else(|_| {
                Err(crate::errors::HsaError::new_err("simulation thread failed"))
            });
            (results, signals.interrupt.take())
        })
    });
    if let Some(err) = interrupt {
        return Err(err);
    }
    results?
        .into_iter()
        .enumerate()
        .map(|(i, run)| {
            let run = run.map_err(|err| prefixed(py, plant_error(err), i))?;
            Ok(PyRun::from_run(py, run))
        })
        .collect()
}

/// `err` with "spec i: " before its message, same class.
fn prefixed(py: Python<'_>, err: PyErr, i: usize) -> PyErr {
    let message = format!("spec {i}: {}", err.value(py));
    PyErr::from_type(err.get_type(py), message)
}

/// The simulation that `simulate`'s arguments describe (defaults: the
/// core's [`SimulationConfig::default`] and the paper's command).
#[allow(clippy::too_many_arguments)]
fn simulation_from(
    scenario: Option<&Bound<'_, PyAny>>,
    duration: Option<&Bound<'_, PyAny>>,
    dt: Option<&Bound<'_, PyAny>>,
    sample_time: Option<&Bound<'_, PyAny>>,
    noise_std: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    params: Option<&Bound<'_, PyAny>>,
    faults: Option<&Bound<'_, PyAny>>,
    command: Option<&Bound<'_, PyAny>>,
    start_time: Option<&Bound<'_, PyAny>>,
    initial_state: Option<&Bound<'_, PyAny>>,
) -> PyResult<Simulation> {
    let defaults = SimulationConfig::default();
    let initial_state = match initial_state.filter(|v| !v.is_none()) {
        None => None,
        Some(values) => {
            let values = signal(values, "initial_state")?;
            let array: [f64; 6] = values.try_into().map_err(|v: Vec<f64>| {
                ParameterError::new_err(format!(
                    "initial_state needs 6 values [x, v, pa, pb, xs, vs], got {}",
                    v.len()
                ))
            })?;
            Some(State::from_array(array))
        }
    };
    let config = SimulationConfig {
        duration: real_or(duration, "duration", defaults.duration)?,
        dt: real_or(dt, "dt", defaults.dt)?,
        sample_time: real_or(sample_time, "sample_time", defaults.sample_time)?,
        noise_std: real_or(noise_std, "noise_std", defaults.noise_std)?,
        seed: match seed.filter(|v| !v.is_none()) {
            None => None,
            Some(value) => Some(seed_value(value, "seed")?),
        },
        start_time: real_or(start_time, "start_time", defaults.start_time)?,
        initial_state,
    };
    let mut schedule = match scenario.filter(|v| !v.is_none()) {
        Some(name) => {
            let name: String = name.extract().map_err(|_| {
                ParameterError::new_err(format!(
                    "scenario must be one of {:?} or None",
                    Scenario::NAMES
                ))
            })?;
            name.parse::<Scenario>().map_err(plant_error)?.faults()
        }
        None => Vec::new(),
    };
    if let Some(faults) = faults.filter(|v| !v.is_none()) {
        let bad = || ParameterError::new_err("faults must be a list of hsa.Fault");
        for fault in faults.try_iter().map_err(|_| bad())? {
            let fault = fault?;
            let fault = fault.cast::<PyFault>().map_err(|_| bad())?;
            schedule.push(fault.get().0.clone());
        }
    }
    let params = match params.filter(|v| !v.is_none()) {
        None => PlantParams::default(),
        Some(p) => p
            .cast::<PyPlantParams>()
            .map_err(|_| ParameterError::new_err("params must be an hsa.PlantParams"))?
            .get()
            .0
            .clone(),
    };
    Ok(Simulation {
        params,
        faults: schedule,
        command: match command.filter(|v| !v.is_none()) {
            Some(c) => command_from(c, &config)?,
            None => Command::paper(),
        },
        config,
    })
}

/// Runs without the GIL, looking for Ctrl-C every 50 ms ([`SignalCheck`];
/// the core calls the monitor every sample and every 4096 steps); draws a
/// progress bar on stderr if asked.
fn run_interruptible(
    simulation: &Simulation,
    progress: bool,
    interrupt: &mut Option<PyErr>,
) -> hsa_plant::Result<hsa_plant::Run> {
    let mut bar: Option<ProgressBar> = None;
    let mut signals = SignalCheck::default();
    let result = simulation.run_with(|p| {
        if progress {
            let bar = bar.get_or_insert_with(|| {
                let bar = ProgressBar::new(p.samples_total as u64);
                if let Ok(style) =
                    ProgressStyle::with_template("{bar:40} {pos}/{len} samples {elapsed}<{eta}")
                {
                    bar.set_style(style);
                }
                bar
            });
            bar.set_position(p.samples_done as u64);
        }
        signals.check()
    });
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    *interrupt = signals.interrupt.take();
    result
}

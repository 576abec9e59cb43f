//! `BatchCore`: the batched environment kernel, stepping into caller-provided NumPy arrays with the
//! GIL released.

use crate::config::{config_dict, config_from_dict};
use crate::errors::{to_py, type_name, InvalidShapeError, UnknownChoiceError};
use crate::sim::metrics_dict;
use cablegym_core::batch::{self, Autoreset, Batch, Overrides, Reason};
use numpy::ndarray::{Dimension, Ix1, Ix2};
use numpy::{
    Element, PyArray, PyArray1, PyArrayMethods, PyReadonlyArray, PyReadonlyArray1,
    PyReadwriteArray, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyIndexError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// (pose, velocity, time) of one robot.
type StateTuple<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, f64);

/// N robots under one configuration (see `cablegym.CableRobotVectorEnv` for the meaning of
/// every option).
#[pyclass(module = "cablegym._core")]
pub struct BatchCore {
    inner: Batch,
}

fn autoreset(mode: &str) -> PyResult<Autoreset> {
    match mode {
        "disabled" => Ok(Autoreset::Disabled),
        "next_step" => Ok(Autoreset::NextStep),
        "same_step" => Ok(Autoreset::SameStep),
        _ => Err(UnknownChoiceError::new_err(format!(
            "unknown autoreset {mode:?}: valid choices are disabled, next_step, same_step"
        ))),
    }
}

fn shape_check(name: &str, got: &[usize], want: &[usize]) -> PyResult<()> {
    if got == want {
        Ok(())
    } else {
        Err(InvalidShapeError::new_err(format!(
            "{name} must have shape {want:?}, got {got:?}"
        )))
    }
}

/// `obj` as a NumPy array of element type `T` with `D`'s dimensions, or a TypeError naming the
/// argument, the array it must be and what it is (pyo3's own conversion error reads "'ndarray'
/// object cannot be cast as 'ndarray'" for a float64 array where float32 is wanted).
fn array_arg<'a, 'py, T: Element, D: Dimension>(
    name: &str,
    obj: &'a Bound<'py, PyAny>,
) -> PyResult<&'a Bound<'py, PyArray<T, D>>> {
    obj.cast::<PyArray<T, D>>().map_err(|_| {
        let want = numpy::dtype::<T>(obj.py());
        let dims = match D::NDIM {
            Some(1) => String::from("1 dimension"),
            Some(n) => format!("{n} dimensions"),
            None => String::from("any number of dimensions"),
        };
        PyTypeError::new_err(format!(
            "{name} must be a numpy array of dtype {want} with {dims}, got {}",
            describe(obj)
        ))
    })
}

/// What `obj` is, for `array_arg`'s message: an array's dtype and shape, else its type.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    match (obj.getattr("dtype"), obj.getattr("shape")) {
        (Ok(dtype), Ok(shape)) => format!("an array of dtype {dtype} and shape {shape}"),
        _ => type_name(obj),
    }
}

/// `a` borrowed for writing. numpy's own extraction panics where the array is read-only or is
/// another argument of the same call; this names the argument in a ValueError instead.
fn writable<'py, T: Element, D: Dimension>(
    name: &str,
    a: &Bound<'py, PyAny>,
) -> PyResult<PyReadwriteArray<'py, T, D>> {
    array_arg::<T, D>(name, a)?.try_readwrite().map_err(|e| {
        PyValueError::new_err(format!(
            "{name} must be a writeable array that no other argument shares ({e})"
        ))
    })
}

/// `a` borrowed for reading, or a ValueError naming it where another argument writes to it.
fn readable<'py, T: Element, D: Dimension>(
    name: &str,
    a: &Bound<'py, PyAny>,
) -> PyResult<PyReadonlyArray<'py, T, D>> {
    array_arg::<T, D>(name, a)?.try_readonly().map_err(|e| {
        PyValueError::new_err(format!(
            "{name} must not share memory with an output argument ({e})"
        ))
    })
}

/// An optional input borrowed for reading (see `readable`).
fn readable_opt<'py, T: Element, D: Dimension>(
    name: &str,
    a: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<PyReadonlyArray<'py, T, D>>> {
    a.map(|a| readable(name, a)).transpose()
}

/// The contiguous data of an optional (N,) input, shape-checked.
fn readonly<'a, T: numpy::Element>(
    name: &str,
    a: &'a Option<PyReadonlyArray1<'_, T>>,
    shape: &[usize],
) -> PyResult<Option<&'a [T]>> {
    match a {
        Some(a) => {
            shape_check(name, a.shape(), shape)?;
            a.as_slice()
                .map(Some)
                .map_err(|_| InvalidShapeError::new_err(format!("{name} must be contiguous")))
        }
        None => Ok(None),
    }
}

fn contiguous<'a, T>(
    name: &str,
    r: Result<&'a mut [T], numpy::NotContiguousError>,
) -> PyResult<&'a mut [T]> {
    r.map_err(|_| InvalidShapeError::new_err(format!("{name} must be C-contiguous")))
}

#[pymethods]
impl BatchCore {
    #[new]
    #[pyo3(signature = (num_envs, seed, config, num_threads=0))]
    fn new(
        num_envs: usize,
        seed: u64,
        config: &Bound<'_, PyDict>,
        num_threads: usize,
    ) -> PyResult<Self> {
        let cfg = config_from_dict(config)?;
        Ok(BatchCore {
            inner: Batch::new(cfg, num_envs, seed, num_threads).map_err(to_py)?,
        })
    }

    /// Number of robots.
    #[getter]
    fn num_envs(&self) -> usize {
        self.inner.len()
    }

    /// Length of an observation.
    #[getter]
    fn obs_dim(&self) -> usize {
        self.inner.config().obs_dim()
    }

    /// Length of an action.
    #[getter]
    fn action_dim(&self) -> usize {
        self.inner.config().action_dim()
    }

    /// Agent steps per episode.
    #[getter]
    fn max_steps(&self) -> usize {
        self.inner.config().max_steps()
    }

    /// Resets the robots where `mask` is true (all when None), writing their rows of `obs`
    /// (N, obs_dim) float32 and `info` (N, INFO_DIM) float64. With `seeds` (N,) uint64, robot i
    /// restarts its stream from seeds[i]. With `mass` (N,) float64, robot i's true mass is
    /// mass[i] instead of the draw from the mass range (still drawn; NaN: the draw); with
    /// `init_pose` (N, 3) float64, it starts at rest at init_pose[i] instead of home plus the
    /// drawn offset (still drawn; a row of NaN: the drawn pose). Only the reset robots' entries
    /// are read and checked, all before any robot is reset.
    #[pyo3(signature = (obs, info, seeds=None, mask=None, mass=None, init_pose=None))]
    #[allow(clippy::too_many_arguments)]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        obs: &Bound<'py, PyAny>,
        info: &Bound<'py, PyAny>,
        seeds: Option<&Bound<'py, PyAny>>,
        mask: Option<&Bound<'py, PyAny>>,
        mass: Option<&Bound<'py, PyAny>>,
        init_pose: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<()> {
        let seeds = readable_opt::<u64, Ix1>("seeds", seeds)?;
        let mask = readable_opt::<bool, Ix1>("mask", mask)?;
        let mass = readable_opt::<f64, Ix1>("mass", mass)?;
        let init_pose = readable_opt::<f64, Ix2>("init_pose", init_pose)?;
        let mut obs = writable::<f32, Ix2>("obs", obs)?;
        let mut info = writable::<f64, Ix2>("info", info)?;
        let n = self.inner.len();
        shape_check("obs", obs.shape(), &[n, self.obs_dim()])?;
        shape_check("info", info.shape(), &[n, batch::INFO_DIM])?;
        let mask = readonly("mask", &mask, &[n])?;
        let seeds = readonly("seeds", &seeds, &[n])?;
        let mass = readonly("mass", &mass, &[n])?;
        let init_pose = match &init_pose {
            Some(p) => {
                shape_check("init_pose", p.shape(), &[n, 3])?;
                Some(
                    p.as_slice()
                        .map_err(|_| InvalidShapeError::new_err("init_pose must be contiguous"))?,
                )
            }
            None => None,
        };
        let overrides = Overrides { mass, init_pose };
        let obs = contiguous("obs", obs.as_slice_mut())?;
        let info = contiguous("info", info.as_slice_mut())?;
        let inner = &mut self.inner;
        py.detach(|| inner.reset_with(seeds, mask, &overrides, obs, info))
            .map_err(to_py)
    }

    /// The batch's options as a dict with the keys of `default_config` (base resolved).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        config_dict(py, self.inner.config())
    }

    /// Steps every robot with `actions` (N, action_dim) float32, writing every output array in
    /// place. `autoreset` is "disabled", "next_step" or "same_step".
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: &Bound<'py, PyAny>,
        autoreset_mode: &str,
        obs: &Bound<'py, PyAny>,
        final_obs: &Bound<'py, PyAny>,
        reward: &Bound<'py, PyAny>,
        terminated: &Bound<'py, PyAny>,
        truncated: &Bound<'py, PyAny>,
        info: &Bound<'py, PyAny>,
    ) -> PyResult<()> {
        let actions = readable::<f32, Ix2>("actions", actions)?;
        let mut obs = writable::<f32, Ix2>("obs", obs)?;
        let mut final_obs = writable::<f32, Ix2>("final_obs", final_obs)?;
        let mut reward = writable::<f32, Ix1>("reward", reward)?;
        let mut terminated = writable::<bool, Ix1>("terminated", terminated)?;
        let mut truncated = writable::<bool, Ix1>("truncated", truncated)?;
        let mut info = writable::<f64, Ix2>("info", info)?;
        let n = self.inner.len();
        let d = self.obs_dim();
        shape_check("actions", actions.shape(), &[n, self.action_dim()])?;
        shape_check("obs", obs.shape(), &[n, d])?;
        shape_check("final_obs", final_obs.shape(), &[n, d])?;
        shape_check("reward", reward.shape(), &[n])?;
        shape_check("terminated", terminated.shape(), &[n])?;
        shape_check("truncated", truncated.shape(), &[n])?;
        shape_check("info", info.shape(), &[n, batch::INFO_DIM])?;
        let mode = autoreset(autoreset_mode)?;
        let actions = actions
            .as_slice()
            .map_err(|_| InvalidShapeError::new_err("actions must be C-contiguous"))?;
        let obs = contiguous("obs", obs.as_slice_mut())?;
        let final_obs = contiguous("final_obs", final_obs.as_slice_mut())?;
        let reward = contiguous("reward", reward.as_slice_mut())?;
        let terminated = contiguous("terminated", terminated.as_slice_mut())?;
        let truncated = contiguous("truncated", truncated.as_slice_mut())?;
        let info = contiguous("info", info.as_slice_mut())?;
        let inner = &mut self.inner;
        py.detach(|| {
            inner.step(
                actions, mode, obs, final_obs, reward, terminated, truncated, info,
            )
        })
        .map_err(to_py)
    }

    /// Mean wall time of `steps` steps with `actions` (N, action_dim) measured inside Rust, s.
    fn time_steps(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        steps: usize,
    ) -> PyResult<f64> {
        let actions = readable::<f32, Ix2>("actions", actions)?;
        shape_check(
            "actions",
            actions.shape(),
            &[self.inner.len(), self.action_dim()],
        )?;
        let actions = actions
            .as_slice()
            .map_err(|_| InvalidShapeError::new_err("actions must be C-contiguous"))?;
        let inner = &mut self.inner;
        py.detach(|| inner.time_steps(actions, steps))
            .map_err(to_py)
    }

    /// The MODEL.md §10 metrics of robot i's last finished episode (None before one finishes).
    fn episode_metrics<'py>(
        &self,
        py: Python<'py>,
        i: i64,
    ) -> PyResult<Option<Bound<'py, PyDict>>> {
        let i = self.check_index(i)?;
        self.inner
            .episode_metrics(i)
            .map(|m| metrics_dict(py, &m))
            .transpose()
    }

    /// The MODEL.md §10 metrics of robot i's current episode so far.
    fn current_metrics<'py>(&self, py: Python<'py>, i: i64) -> PyResult<Bound<'py, PyDict>> {
        let i = self.check_index(i)?;
        let m = self
            .inner
            .current_metrics(i)
            .ok_or_else(|| PyIndexError::new_err("env index"))?;
        metrics_dict(py, &m)
    }

    /// Robot i's (pose, velocity, time).
    fn state<'py>(&self, py: Python<'py>, i: i64) -> PyResult<StateTuple<'py>> {
        let i = self.check_index(i)?;
        let (s, t) = self
            .inner
            .state(i)
            .ok_or_else(|| PyIndexError::new_err("env index"))?;
        Ok((
            PyArray1::from_slice(py, s.pose.as_slice()),
            PyArray1::from_slice(py, s.vel.as_slice()),
            t,
        ))
    }

    /// Robot i's reference poses at `times` (K,) as a (K, 3) array.
    fn reference_poses<'py>(
        &self,
        py: Python<'py>,
        i: i64,
        times: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let i = self.check_index(i)?;
        let times = readable::<f64, Ix1>("times", times)?;
        let times = times.as_array();
        let out = numpy::PyArray2::<f64>::zeros(py, [times.len(), 3], false);
        {
            let mut rw = out.readwrite();
            let mut a = rw.as_array_mut();
            for (k, t) in times.iter().enumerate() {
                let p = self.inner.reference_pose(i, *t).unwrap_or_default();
                for j in 0..3 {
                    a[[k, j]] = p[j];
                }
            }
        }
        Ok(out)
    }

    /// Every robot's state, draws, clock, streams and metrics as bytes, for `restore`.
    fn snapshot<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.inner.snapshot())
    }

    /// Continues from a `snapshot` of a batch with the same options and size (the thread count
    /// may differ). Raises InvalidParameterError or InvalidShapeError, leaving the batch as it
    /// was, for anything else.
    fn restore(&mut self, state: &[u8]) -> PyResult<()> {
        self.inner.restore(state).map_err(to_py)
    }
}

impl BatchCore {
    /// `i` as a robot's index, or an IndexError naming the valid ones (a negative `i` too:
    /// pyo3's conversion to usize would raise OverflowError).
    fn check_index(&self, i: i64) -> PyResult<usize> {
        match usize::try_from(i) {
            Ok(i) if i < self.inner.len() => Ok(i),
            _ => Err(PyIndexError::new_err(format!(
                "env index {i} out of range: valid indices are 0..{} ({} envs)",
                self.inner.len() - 1,
                self.inner.len()
            ))),
        }
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<BatchCore>()?;
    m.add("INFO_DIM", batch::INFO_DIM)?;
    m.add("INFO_TENSION", batch::INFO_TENSION)?;
    m.add("INFO_TRACKING_ERROR", batch::INFO_TRACKING_ERROR)?;
    m.add("INFO_REWARD_TERMS", batch::INFO_REWARD_TERMS)?;
    m.add("INFO_REASON", batch::INFO_REASON)?;
    m.add("INFO_SLACK_EVENTS", batch::INFO_SLACK_EVENTS)?;
    m.add("INFO_SLACK_TIME", batch::INFO_SLACK_TIME)?;
    m.add("INFO_INFEASIBLE_TICKS", batch::INFO_INFEASIBLE_TICKS)?;
    m.add("INFO_TIME", batch::INFO_TIME)?;
    m.add("INFO_MASS", batch::INFO_MASS)?;
    m.add("INFO_TORQUE", batch::INFO_TORQUE)?;
    m.add("INFO_OBSERVER_DELAY", batch::INFO_OBSERVER_DELAY)?;
    m.add("INFO_MEASUREMENT_DELAY", batch::INFO_MEASUREMENT_DELAY)?;
    m.add("INFO_BASE_REWARD", batch::INFO_BASE_REWARD)?;
    m.add("MAX_THREADS", batch::MAX_THREADS)?;
    m.add("TERMINATION_REASONS", Reason::NAMES.to_vec())?;
    m.add("OBS_BOUND", cablegym_core::env::OBS_BOUND)?;
    Ok(())
}

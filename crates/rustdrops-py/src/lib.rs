//! Thin Python binding of rustdrops-core: maps engine errors to the `rustdrops.errors`
//! exceptions, releases the GIL during integration, and hands trajectories to Python as Arrow
//! record batches (zero copy through the Arrow C data interface).

// PyO3 return types are what they are; `Ok(x?)` converts numpy's error into PyErr.
#![allow(clippy::type_complexity, clippy::needless_question_mark)]

use std::sync::Arc;

use arrow_array::{ArrayRef, Float64Array, Int32Array, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString};
use pyo3_arrow::PyRecordBatch;

use rustdrops_core as core;
use rustdrops_core::params::{Kind, Value, SCHEMA};
use rustdrops_core::{Dynamics, Error, InitSpec, Params, SampleSpec, Stencil};

fn raise(py: Python<'_>, e: Error) -> PyErr {
    let (name, key) = match &e {
        Error::Config { key, .. } => ("ConfigError", Some(key.clone())),
        Error::Blowup { .. } | Error::Courant { .. } => ("BlowupError", None),
        Error::Escape { .. } => ("EscapeError", None),
        Error::Checkpoint(_) => ("CheckpointError", None),
    };
    let msg = e.to_string();
    let built = (|| -> PyResult<PyErr> {
        let cls = py.import("rustdrops.errors")?.getattr(name)?;
        let obj = match key {
            Some(k) => cls.call1((msg.clone(), k))?,
            None => cls.call1((msg.clone(),))?,
        };
        Ok(PyErr::from_value(obj))
    })();
    built.unwrap_or_else(|_| PyRuntimeError::new_err(msg))
}

/// A config value from Python, converted by the key's schema kind (the messages name the key
/// and read as Python would print the value).
fn value_from_py(
    py: Python<'_>,
    sp: &core::params::ParamSpec,
    obj: &Bound<'_, PyAny>,
) -> PyResult<Value> {
    let key = sp.name;
    let fail = |msg: String| raise(py, Error::config(key, msg));
    let repr = |o: &Bound<'_, PyAny>| {
        o.repr()
            .map(|r| r.to_string())
            .unwrap_or_else(|_| "?".into())
    };
    if obj.is_none() {
        return Ok(Value::None);
    }
    let is_bool = obj.is_instance_of::<PyBool>();
    let is_text = obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>();
    let int_of = |o: &Bound<'_, PyAny>| -> Option<i64> {
        if o.is_instance_of::<PyBool>() {
            return None;
        }
        if o.is_instance_of::<PyFloat>() {
            let f: f64 = o.extract().ok()?;
            return (f.is_finite() && f.fract() == 0.0 && f.abs() < 9.2e18).then_some(f as i64);
        }
        o.extract::<i64>().ok()
    };
    match sp.kind {
        Kind::Int => match int_of(obj) {
            Some(i) => Ok(Value::Int(i)),
            None if !is_bool && obj.is_instance_of::<PyInt>() => Err(fail(format!(
                "must be an integer below 2**63 in magnitude, got {}",
                repr(obj)
            ))),
            None => Err(fail(format!("must be an integer, got {}", repr(obj)))),
        },
        Kind::Float => match (is_bool || is_text, obj.extract::<f64>()) {
            (false, Ok(x)) => Ok(Value::Float(x)),
            _ => Err(fail(format!("must be a number, got {}", repr(obj)))),
        },
        Kind::Choice(_) => match obj.extract::<String>() {
            Ok(t) if obj.is_instance_of::<PyString>() => Ok(Value::Str(t)),
            _ => Err(fail(format!("must be a string, got {}", repr(obj)))),
        },
        Kind::Pairs => {
            let bad = || fail("must be a list of [x, y] pairs".into());
            if is_text {
                return Err(bad());
            }
            let mut out = Vec::new();
            for item in obj.try_iter().map_err(|_| bad())? {
                let item = item.map_err(|_| bad())?;
                if item.is_instance_of::<PyString>() || item.len().ok() != Some(2) {
                    return Err(bad());
                }
                let c = |i: usize| -> PyResult<f64> {
                    item.get_item(i)
                        .and_then(|v| v.extract::<f64>())
                        .map_err(|_| bad())
                };
                out.push((c(0)?, c(1)?));
            }
            Ok(Value::Pairs(out))
        }
        Kind::Ints => {
            if is_text {
                return Err(fail("must be a list of droplet indices".into()));
            }
            let it = obj
                .try_iter()
                .map_err(|_| fail("must be a list of droplet indices".into()))?;
            let mut out = Vec::new();
            for item in it {
                let item = item?;
                let i = (!item.is_instance_of::<PyFloat>())
                    .then(|| int_of(&item))
                    .flatten()
                    .ok_or_else(|| fail("must be a list of integers".into()))?;
                out.push(i);
            }
            Ok(Value::Ints(out))
        }
    }
}

fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::None => py.None().into_bound(py),
        Value::Int(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => x.into_pyobject(py)?.into_any(),
        Value::Str(t) => t.into_pyobject(py)?.into_any(),
        Value::Pairs(p) => PyList::new(py, p.iter().map(|&(x, y)| (x, y)))?.into_any(),
        Value::Ints(v) => PyList::new(py, v)?.into_any(),
    })
}

fn values_dict<'py>(py: Python<'py>, vals: &[(&str, Value)]) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (k, v) in vals {
        out.set_item(k, value_to_py(py, v)?)?;
    }
    Ok(out)
}

/// The engine parameters from a dict keyed by config name (e.g. `Config.engine_params()`);
/// kinds are checked, ranges are not. Keys with a constant default may be omitted.
fn params_from(py: Python<'_>, d: &Bound<'_, PyDict>) -> PyResult<Params> {
    let mut vals: Vec<(&str, Value)> = Vec::new();
    for sp in SCHEMA.iter().filter(|s| s.engine) {
        if let Some(obj) = d.get_item(sp.name)? {
            vals.push((sp.name, value_from_py(py, sp, &obj)?));
        }
    }
    let lookup = |k: &str| {
        vals.iter()
            .find(|(n, _)| *n == k)
            .map(|(_, v)| v.clone())
            .filter(|v| !v.is_none())
    };
    Params::from_values(&lookup).map_err(|e| raise(py, e))
}

/// The schema of every config key (one dict per key, in order): name, group, kind ("int",
/// "float", "str", "pairs", "ints"), choices, default (None if optional), default_rule (how an
/// optional key is derived, or what leaving it out means), derived, optional, range (the text
/// of the error messages), lo / lo_inclusive / hi / hi_inclusive, doc, engine (a field of the
/// engine's parameters).
#[pyfunction]
fn param_schema<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    use core::params::Default as D;
    let out = PyList::empty(py);
    for sp in SCHEMA {
        let d = PyDict::new(py);
        d.set_item("name", sp.name)?;
        d.set_item("group", sp.group.name())?;
        d.set_item("kind", sp.kind.name())?;
        match sp.kind {
            Kind::Choice(names) => d.set_item("choices", PyList::new(py, names)?)?,
            _ => d.set_item("choices", py.None())?,
        }
        d.set_item("default", value_to_py(py, &sp.default.value())?)?;
        let rule = match sp.default {
            D::Derived(r) | D::Unset(r) => Some(r),
            _ => None,
        };
        d.set_item("default_rule", rule)?;
        d.set_item("derived", matches!(sp.default, D::Derived(_)))?;
        d.set_item("optional", sp.default.optional())?;
        let has_range = sp.range.lo.is_some() || sp.range.hi.is_some();
        d.set_item("range", has_range.then(|| sp.range.text(sp.kind)))?;
        d.set_item("lo", sp.range.lo.map(|b| b.value))?;
        d.set_item("lo_inclusive", sp.range.lo.map(|b| b.inclusive))?;
        d.set_item("hi", sp.range.hi.map(|b| b.value))?;
        d.set_item("hi_inclusive", sp.range.hi.map(|b| b.inclusive))?;
        d.set_item("doc", sp.doc)?;
        d.set_item("engine", sp.engine)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Check a whole configuration (every key's kind and range, the checks between keys and the
/// engine's) and resolve its derived defaults. Returns a dict: "values" (every key as given,
/// normalised), "resolved" (derived defaults filled in), "engine" (the engine's parameters)
/// and "derived" (alpha, kappa, ..., n_droplets).
#[pyfunction]
fn resolve_config<'py>(
    py: Python<'py>,
    config: &Bound<'py, PyDict>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut items: Vec<(String, Value)> = Vec::with_capacity(config.len());
    for (k, obj) in config.iter() {
        let key: String = k.extract()?;
        let sp = core::params::find_spec(&key)
            .ok_or_else(|| raise(py, Error::config(&key, "unknown config key")))?;
        items.push((key, value_from_py(py, sp, &obj)?));
    }
    let r = core::params::resolve(&items).map_err(|e| raise(py, e))?;
    let out = PyDict::new(py);
    out.set_item("values", values_dict(py, &r.values)?)?;
    out.set_item("resolved", values_dict(py, &r.resolved)?)?;
    out.set_item("engine", values_dict(py, &r.params.fields())?)?;
    let der = derived(py, &r.params)?;
    der.set_item("n_droplets", r.n_droplets)?;
    out.set_item("derived", der)?;
    Ok(out)
}

/// Default subdomain side for R, xi and Pe*d (measured deformation table; see
/// `rustdrops_core::params::auto_l_sub`).
#[pyfunction]
#[pyo3(name = "auto_l_sub", signature = (r, xi, ped = 0.0))]
fn auto_l_sub_py(r: f64, xi: f64, ped: f64) -> usize {
    core::params::auto_l_sub(r, xi, ped)
}

/// Relative growth of a droplet's half-width in shear at Pe*d (measured).
#[pyfunction]
#[pyo3(name = "deformation_growth")]
fn deformation_growth_py(ped: f64) -> f64 {
    core::params::deformation_growth(ped)
}

/// Validate the engine parameters (a dict keyed by config name); returns derived quantities.
#[pyfunction]
fn validate<'py>(py: Python<'py>, params: &Bound<'py, PyDict>) -> PyResult<Bound<'py, PyDict>> {
    let p = params_from(py, params)?;
    p.validate().map_err(|e| raise(py, e))?;
    derived(py, &p)
}

fn derived<'py>(py: Python<'py>, p: &Params) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("alpha", p.alpha())?;
    out.set_item("kappa", p.kappa())?;
    out.set_item("sigma", p.sigma())?;
    out.set_item("V", p.v_unit())?;
    out.set_item("vmax", p.vmax())?;
    out.set_item("dt_bound", p.dt_bound())?;
    out.set_item("dt_bound_integrator", p.integrator_bound())?;
    let (w, h) = p.box_dims();
    out.set_item("box", (w, h))?;
    out.set_item("Ca", p.capillary())?;
    out.set_item(
        "G",
        core::stokes::g_for_centreline(p.l, p.eta, p.friction, p.vmax()),
    )?;
    Ok(out)
}

/// Explicit-Euler stability bound for the given parameters (no other checks).
#[pyfunction]
fn stability_bound(py: Python<'_>, params: &Bound<'_, PyDict>) -> PyResult<f64> {
    Ok(params_from(py, params)?.dt_bound())
}

/// Default dt for (d, dynamics) with the given eps, xi, M and Laplacian.
#[pyfunction]
fn default_dt(d: f64, dynamics: &str, eps: f64, xi: f64, m: f64, laplacian: &str) -> PyResult<f64> {
    let dy = Dynamics::parse(dynamics).unwrap_or(Dynamics::CahnHilliard);
    let st = Stencil::parse(laplacian).unwrap_or(Stencil::Five);
    Ok(core::params::default_dt(d, dy, eps, xi, m, st.lam_max()))
}

/// Wall seconds of `steps` steps of the tight reference kernel (n boxes of w x h sites, 1 thread
/// per `threads`, 0 = all cores); for `rustdrops bench`.
#[pyfunction]
fn reference_kernel_seconds(
    py: Python<'_>,
    n: usize,
    w: usize,
    h: usize,
    steps: usize,
    threads: usize,
) -> f64 {
    py.detach(|| core::refkernel::reference_seconds(n, w, h, steps, threads))
}

/// Number of droplets the packing fraction gives.
#[pyfunction]
fn n_for_packing(
    py: Python<'_>,
    params: &Bound<'_, PyDict>,
    packing_fraction: f64,
) -> PyResult<usize> {
    Ok(core::sim::n_for_packing(
        &params_from(py, params)?,
        packing_fraction,
    ))
}

fn f64col(name: &str, v: Vec<f64>) -> (Field, ArrayRef) {
    (
        Field::new(name, DataType::Float64, false),
        Arc::new(Float64Array::from(v)) as ArrayRef,
    )
}

/// The engine object behind `rustdrops.Simulation`.
#[pyclass(module = "rustdrops._rustdrops")]
struct Engine {
    sim: core::Simulation,
}

#[pymethods]
impl Engine {
    #[new]
    #[pyo3(signature = (params, centers, frozen, packing_fraction, seed, threads))]
    fn new(
        py: Python<'_>,
        params: &Bound<'_, PyDict>,
        centers: Vec<(f64, f64)>,
        frozen: Vec<usize>,
        packing_fraction: f64,
        seed: u64,
        threads: usize,
    ) -> PyResult<Self> {
        let p = params_from(py, params)?;
        let init = InitSpec {
            centers,
            packing_fraction,
            seed,
            frozen,
        };
        let sim = py
            .detach(|| core::Simulation::new(p, &init, threads))
            .map_err(|e| raise(py, e))?;
        Ok(Engine { sim })
    }

    #[getter]
    fn n(&self) -> usize {
        self.sim.n()
    }
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }
    #[getter]
    fn step(&self) -> u64 {
        self.sim.step
    }
    #[getter]
    fn relax_steps(&self) -> u64 {
        self.sim.relax_steps
    }
    #[getter]
    fn threads(&self) -> usize {
        self.sim.threads()
    }
    /// Wall seconds of the FlowSolve phase (force gather, transforms, solves) since the
    /// engine was built; 0 under a flow that needs no solve.
    #[getter]
    fn flow_seconds(&self) -> f64 {
        self.sim.flow_seconds()
    }
    #[getter]
    fn box_shape(&self) -> (usize, usize) {
        (self.sim.geom.h, self.sim.geom.w)
    }

    fn derived<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        derived(py, &self.sim.params)
    }

    fn set_check_every(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.sim.set_check_every(n).map_err(|e| raise(py, e))
    }

    fn set_pe(&mut self, py: Python<'_>, pe: f64) -> PyResult<()> {
        self.sim.set_pe(pe).map_err(|e| raise(py, e))
    }

    /// Relax t time units at Pe = 0.
    fn relax(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        let sim = &mut self.sim;
        py.detach(|| sim.relax(t)).map_err(|e| raise(py, e))
    }

    /// Advance t time units with the flow on.
    fn advance(&mut self, py: Python<'_>, t: f64) -> PyResult<()> {
        let sim = &mut self.sim;
        py.detach(|| sim.advance(t)).map_err(|e| raise(py, e))
    }

    /// Advance n steps with the flow on.
    fn advance_steps(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let sim = &mut self.sim;
        py.detach(|| sim.advance_n(n)).map_err(|e| raise(py, e))
    }

    /// Current observations as a pyarrow RecordBatch (droplet, x, y, mass, area, Ixx, Ixy, Iyy).
    fn observe<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let obs = self.sim.observe();
        let cols = vec![
            (
                Field::new("droplet", DataType::Int32, false),
                Arc::new(Int32Array::from_iter_values(0..obs.len() as i32)) as ArrayRef,
            ),
            f64col("x", obs.iter().map(|o| o.x).collect()),
            f64col("y", obs.iter().map(|o| o.y).collect()),
            f64col("mass", obs.iter().map(|o| o.mass).collect()),
            f64col("area", obs.iter().map(|o| o.area).collect()),
            f64col("Ixx", obs.iter().map(|o| o.ixx).collect()),
            f64col("Ixy", obs.iter().map(|o| o.ixy).collect()),
            f64col("Iyy", obs.iter().map(|o| o.iyy).collect()),
        ];
        batch(py, cols)
    }

    /// Take `count` samples `every` time units apart; returns (trajectory batch, extras dict).
    /// With `tail = False` the state stops one velocity window after the last sample.
    #[pyo3(signature = (count, every, overlap_stride=0, overlap_dy=2, tail=true))]
    #[allow(clippy::too_many_arguments)]
    fn run_samples<'py>(
        &mut self,
        py: Python<'py>,
        count: usize,
        every: u64,
        overlap_stride: usize,
        overlap_dy: usize,
        tail: bool,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
        let spec = SampleSpec {
            count,
            every,
            overlap_stride,
            overlap_dy,
            tail,
        };
        let sim = &mut self.sim;
        let blk = py
            .detach(|| sim.run_samples(spec))
            .map_err(|e| raise(py, e))?;
        let l = self.sim.geom.l;
        let lx = self.sim.geom.lx;
        let cols = vec![
            f64col("t", blk.t),
            (
                Field::new("droplet", DataType::Int32, false),
                Arc::new(Int32Array::from(blk.droplet)) as ArrayRef,
            ),
            f64col("x", blk.x),
            f64col("y", blk.y),
            f64col("vx", blk.vx),
            f64col("vy", blk.vy),
            f64col("mass", blk.mass),
            f64col("area", blk.area),
            f64col("Ixx", blk.ixx),
            f64col("Ixy", blk.ixy),
            f64col("Iyy", blk.iyy),
        ];
        let rb = batch(py, cols)?;
        let extra = PyDict::new(py);
        let ns = count;
        let mom = blk.momentum.into_pyarray(py).reshape([ns, l])?;
        let den = blk.density.into_pyarray(py).reshape([ns, l])?;
        extra.set_item("momentum", mom)?;
        extra.set_item("density", den)?;
        let no = blk.overlap_t.len();
        let nb = if no > 0 {
            blk.overlap.len() / (no * lx)
        } else {
            0
        };
        extra.set_item("overlap_t", blk.overlap_t.into_pyarray(py))?;
        extra.set_item(
            "overlap",
            blk.overlap.into_pyarray(py).reshape([no, nb, lx])?,
        )?;
        Ok((rb, extra))
    }

    /// Droplet i's box interior (rows = y) and its origin (ox, oy) in global sites.
    fn box_field<'py>(
        &self,
        py: Python<'py>,
        i: usize,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, (i64, i64))> {
        let b =
            self.sim.boxes.get(i).ok_or_else(|| {
                pyo3::exceptions::PyIndexError::new_err("droplet index out of range")
            })?;
        let g = self.sim.geom;
        let a = b.interior(&g).into_pyarray(py).reshape([g.h, g.w])?;
        Ok((a, (b.ox, b.oy)))
    }

    /// Replace droplet i's box interior (same shape as box_field returns).
    fn set_box_field(&mut self, i: usize, data: Vec<f64>) -> PyResult<()> {
        let g = self.sim.geom;
        if data.len() != g.w * g.h {
            return Err(pyo3::exceptions::PyValueError::new_err("wrong field size"));
        }
        let b =
            self.sim.boxes.get_mut(i).ok_or_else(|| {
                pyo3::exceptions::PyIndexError::new_err("droplet index out of range")
            })?;
        b.set_interior(&g, &data);
        Ok(())
    }

    /// Droplet i's field on the global L x Lx grid.
    fn global_field<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        if i >= self.sim.n() {
            return Err(pyo3::exceptions::PyIndexError::new_err(
                "droplet index out of range",
            ));
        }
        let g = self.sim.geom;
        Ok(self
            .sim
            .global_field(i)
            .into_pyarray(py)
            .reshape([g.l, g.lx])?)
    }

    /// (h, q) = (sum phi^2, sum phi^4) on the global grid.
    fn h_q<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let g = self.sim.geom;
        let (h, q) = self.sim.h_q();
        Ok((
            h.into_pyarray(py).reshape([g.l, g.lx])?,
            q.into_pyarray(py).reshape([g.l, g.lx])?,
        ))
    }

    /// (label, phi_max) on the global grid for pictures.
    fn composite<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<i32>>, Bound<'py, PyArray2<f64>>)> {
        let g = self.sim.geom;
        let (lab, best) = self.sim.composite();
        Ok((
            lab.into_pyarray(py).reshape([g.l, g.lx])?,
            best.into_pyarray(py).reshape([g.l, g.lx])?,
        ))
    }

    fn overlap_profile<'py>(
        &self,
        py: Python<'py>,
        dy: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self.sim.geom;
        let v = self.sim.overlap_profile(dy);
        let nb = v.len() / g.lx;
        Ok(v.into_pyarray(py).reshape([nb, g.lx])?)
    }

    fn row_mass<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self.sim.geom;
        Ok(self
            .sim
            .row_mass()
            .into_pyarray(py)
            .reshape([self.sim.n(), g.l])?)
    }

    /// The fluid velocity of the state now (drive on): u_x (L x Lx, at (x = i, y = j + 1/2))
    /// and u_y ((L + 1) x Lx, at (x = i + 1/2, y = j)); solved afresh under flow = "stokes".
    fn velocity<'py>(
        &mut self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let (l, lx) = (self.sim.geom.l, self.sim.geom.lx);
        let sim = &mut self.sim;
        let f = py.detach(|| sim.velocity_now()).map_err(|e| raise(py, e))?;
        let a = f.ux.into_pyarray(py).reshape([l, lx])?;
        let b = f.uy.into_pyarray(py).reshape([l + 1, lx])?;
        Ok((a, b))
    }

    /// The streamfunction of the state now at the cell corners ((L + 1) x Lx, at (x = i,
    /// y = j)), psi = 0 on the lower wall (for a flow without one, the running sum of u_x).
    fn stream_function<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (l, lx) = (self.sim.geom.l, self.sim.geom.lx);
        let sim = &mut self.sim;
        let f = py.detach(|| sim.velocity_now()).map_err(|e| raise(py, e))?;
        let psi = f.psi.unwrap_or_default();
        Ok(psi.into_pyarray(py).reshape([l + 1, lx])?)
    }

    /// The mobile droplets' net force on the fluid now, (F_x, F_y) summed over the channel
    /// before any removal of its mean, under a flow solved from the droplets; None otherwise.
    fn net_force(&mut self, py: Python<'_>) -> PyResult<Option<(f64, f64)>> {
        let sim = &mut self.sim;
        py.detach(|| sim.net_force_now()).map_err(|e| raise(py, e))
    }

    fn frozen(&self) -> Vec<bool> {
        self.sim.boxes.iter().map(|b| b.frozen).collect()
    }

    fn to_bytes<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        PyBytes::new(py, &self.sim.to_bytes())
    }

    fn load_bytes(&mut self, py: Python<'_>, data: &[u8]) -> PyResult<()> {
        self.sim.load_bytes(data).map_err(|e| raise(py, e))
    }

    /// A relaxed state (no flow time) of a simulation that differs from this one at most in
    /// Pe: fields, boxes, clocks and flow state, as if this one had relaxed.
    fn load_relaxed(&mut self, py: Python<'_>, data: &[u8]) -> PyResult<()> {
        self.sim.load_relaxed(data).map_err(|e| raise(py, e))
    }

    /// Fields and box positions of a state saved under other numerics (dt, stencil, ...);
    /// the flow clock at zero and the relaxation's at `relax_steps` (a warm-up's fields count
    /// as that many steps). For work-precision studies and the relaxation's warm-up.
    #[pyo3(signature = (data, relax_steps = 0))]
    fn load_fields(&mut self, py: Python<'_>, data: &[u8], relax_steps: u64) -> PyResult<()> {
        self.sim
            .load_fields_relaxed(data, relax_steps)
            .map_err(|e| raise(py, e))
    }
}

fn batch<'py>(py: Python<'py>, cols: Vec<(Field, ArrayRef)>) -> PyResult<Bound<'py, PyAny>> {
    let (fields, arrays): (Vec<Field>, Vec<ArrayRef>) = cols.into_iter().unzip();
    let rb = RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    PyRecordBatch::new(rb).into_pyarrow(py)
}

#[pymodule]
fn _rustdrops(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Engine>()?;
    m.add_function(wrap_pyfunction!(validate, m)?)?;
    m.add_function(wrap_pyfunction!(param_schema, m)?)?;
    m.add_function(wrap_pyfunction!(resolve_config, m)?)?;
    m.add_function(wrap_pyfunction!(auto_l_sub_py, m)?)?;
    m.add_function(wrap_pyfunction!(deformation_growth_py, m)?)?;
    m.add_function(wrap_pyfunction!(stability_bound, m)?)?;
    m.add_function(wrap_pyfunction!(default_dt, m)?)?;
    m.add_function(wrap_pyfunction!(n_for_packing, m)?)?;
    m.add_function(wrap_pyfunction!(reference_kernel_seconds, m)?)?;
    m.add_function(wrap_pyfunction!(flow_solve, m)?)?;
    Ok(())
}

/// Stokes/Brinkman flow in the channel (rustdrops_core::stokes; grid positions in
/// python/rustdrops/flow.py). fx: (L, Lx) on the u_x faces, fy: (L+1, Lx) on the u_y faces,
/// obstacle: (L, Lx) at the sites or None. Returns (u_x, u_y, psi, setup_s, solve_s): the solver is
/// built (and factored) once, then the solve is repeated `repeat` times (timing; same result);
/// `solve_s` is the mean time of one solve. `method`: "auto" (Fourier; with an obstacle the
/// capacitance correction, or sparse Cholesky beyond its face limit) or "sparse" (sparse
/// Cholesky always; cross-checks and benchmarks). The GIL is released during setup and solves.
#[pyfunction]
#[pyo3(signature = (fx, fy, eta, friction, g, obstacle=None, repeat=1, method="auto"))]
#[allow(clippy::too_many_arguments)]
fn flow_solve<'py>(
    py: Python<'py>,
    fx: numpy::PyReadonlyArray2<'py, f64>,
    fy: numpy::PyReadonlyArray2<'py, f64>,
    eta: f64,
    friction: f64,
    g: f64,
    obstacle: Option<numpy::PyReadonlyArray2<'py, f64>>,
    repeat: usize,
    method: &str,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    f64,
    f64,
)> {
    use numpy::PyUntypedArrayMethods;
    let method = match method {
        "auto" => core::stokes::Method::Auto,
        "sparse" => core::stokes::Method::Sparse,
        other => {
            return Err(raise(
                py,
                Error::config(
                    "method",
                    format!("must be \"auto\" or \"sparse\", got {other:?}"),
                ),
            ))
        }
    };
    let (l, lx) = (fx.shape()[0], fx.shape()[1]);
    if fy.shape() != [l + 1, lx] {
        return Err(raise(
            py,
            Error::config(
                "fy",
                format!("has shape {:?}, expected ({}, {lx})", fy.shape(), l + 1),
            ),
        ));
    }
    let fxv: Vec<f64> = fx.as_array().iter().copied().collect();
    let fyv: Vec<f64> = fy.as_array().iter().copied().collect();
    let obs: Option<Vec<f64>> = match &obstacle {
        Some(o) => {
            if o.shape() != [l, lx] {
                return Err(raise(
                    py,
                    Error::config(
                        "obstacle",
                        format!("has shape {:?}, expected ({l}, {lx})", o.shape()),
                    ),
                ));
            }
            Some(o.as_array().iter().copied().collect())
        }
        None => None,
    };
    let res = py.detach(|| -> core::Result<(core::stokes::Flow, f64, f64)> {
        let t0 = std::time::Instant::now();
        let mut s =
            core::stokes::StokesSolver::with_method(l, lx, eta, friction, obs.as_deref(), method)?;
        let mut out = s.new_flow();
        let setup = t0.elapsed().as_secs_f64();
        let t1 = std::time::Instant::now();
        for _ in 0..repeat.max(1) {
            s.solve(&fxv, &fyv, g, &mut out)?;
        }
        let solve = t1.elapsed().as_secs_f64() / repeat.max(1) as f64;
        Ok((out, setup, solve))
    });
    let (out, setup, solve) = res.map_err(|e| raise(py, e))?;
    Ok((
        out.ux.into_pyarray(py).reshape([l, lx])?,
        out.uy.into_pyarray(py).reshape([l + 1, lx])?,
        out.psi.into_pyarray(py).reshape([l + 1, lx])?,
        setup,
        solve,
    ))
}

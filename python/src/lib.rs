//! `poekin._poekin`: the compiled half of the Python package, a thin PyO3 layer over the
//! `poekin` library. Arrays come in as NumPy arrays (or anything `numpy.asarray` reads) and go
//! out as NumPy arrays; every bad argument is a Python exception naming it, never a panic;
//! batches release the GIL. The pure-Python half (`python/poekin/`) re-exports these names and
//! adds the adapters.

mod arrays;
mod batch;
mod dynamics;
mod errors;
mod excite;
mod identify;
mod ik;
mod kinematics;
mod robot;

use pyo3::prelude::*;

#[pymodule]
fn _poekin(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<ik::IkResult>()?;
    m.add("SpecError", py.get_type::<errors::SpecError>())?;
    m.add("RobotFileError", py.get_type::<errors::RobotFileError>())?;
    m.add_function(wrap_pyfunction!(robot::shipped_robots, m)?)?;
    m.add_function(wrap_pyfunction!(identify::identify, m)?)?;
    m.add_function(wrap_pyfunction!(excite::excite, m)?)?;
    m.add_function(wrap_pyfunction!(excite::excitation_samples, m)?)?;
    Ok(())
}

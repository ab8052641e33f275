//! The benchmark cases of the compiled-in generated modules (`poekin::generated`): each
//! module's functions are monomorphised for its joint count, so the cases are built per module
//! by [`generated_cases`], which `poekin bench --engine generated` calls.

use std::hint::black_box;

use nalgebra::{Matrix4, SMatrix};
use poekin::batch::{Frame, Lane, Pose, SpaceJacobian};
use poekin::generated::{self, Compiled};

use super::{Case, batch_cases, batch_store_case, scalar_case};

/// The cases of one module's frame `$f` (an index of the module's `FRAMES`) over `$qs`.
macro_rules! module_cases {
    ($m:ident, $f:expr, $qs:expr) => {{
        use generated::$m;
        /// The frame `.0` through the by-index dispatcher, at any lane width.
        struct ByIndex(usize);
        impl Frame<{ $m::N }> for ByIndex {
            fn fk<T: Lane>(&self, q: &[T; $m::N]) -> Pose<T> {
                $m::fk(self.0, q).unwrap_or_else(Matrix4::zeros)
            }
            fn fk_jacobian<T: Lane>(
                &self,
                q: &[T; $m::N],
            ) -> (Pose<T>, SpaceJacobian<T, { $m::N }>) {
                $m::fk_jacobian(self.0, q).unwrap_or_else(|| (Matrix4::zeros(), SMatrix::zeros()))
            }
        }
        let f: usize = $f;
        let arrays: Vec<[f64; $m::N]> = $qs
            .iter()
            .map(|q| <[f64; $m::N]>::try_from(q.as_slice()).ok())
            .collect::<Option<_>>()?;
        $m::fk(f, arrays.first()?)?;
        let arrays = std::rc::Rc::new(arrays);
        // The results are black-boxed by reference: by value, the 424-byte
        // `Option<(pose, Jacobian)>` is moved into `black_box`'s argument by a `memcpy` whose
        // wide loads read the callee's fresh 8-byte stores (docs/benchmarks.md).
        let mut cases = vec![
            scalar_case("generated", "fk", arrays.clone(), move |q| {
                black_box(&$m::fk(f, q));
            }),
            scalar_case("generated", "jacobian_space", arrays.clone(), move |q| {
                black_box(&$m::jacobian_space(f, q));
            }),
            scalar_case("generated", "fk_jacobian", arrays.clone(), move |q| {
                black_box(&$m::fk_jacobian(f, q));
            }),
        ];
        cases.extend(batch_cases(
            ["simd_x4", "simd_frame"],
            arrays.clone(),
            move |q| $m::fk(f, q).unwrap_or_else(Matrix4::zeros),
            move |q| $m::fk_jacobian(f, q).unwrap_or_else(|| (Matrix4::zeros(), SMatrix::zeros())),
            ByIndex(f),
        ));
        cases.push(batch_store_case::<{ $m::N }>(arrays.len()));
        Some(cases)
    }};
}

/// The benchmark cases of the generated `fk`, `jacobian_space` and `fk_jacobian` of the spec's
/// frame `frame` over `qs` (engine `generated`, ns per call), called with fixed-size arrays (no
/// conversion in the timed loop), then batched `fk` and `fk_jacobian` through the by-index
/// dispatcher, per configuration (gathering and scattering included): four lanes through the
/// closure API (engine `simd_x4`, `poekin::batch::fk_batch`) and the frame API (engine
/// `simd_frame`, `poekin::batch::fk_batch_frame`, eight lanes on an AVX-512 CPU), and the batch
/// FK + Jacobian's output stores alone (engine `memory`, a `memset` of buffers of their size).
/// The batch rows of one thread share their output buffers. `None` for a frame not compiled
/// in, a wrong q length, no configurations or a module this list does not know.
pub fn generated_cases(c: &Compiled, frame: usize, qs: &[Vec<f64>]) -> Option<Vec<Case<'static>>> {
    let f = c.spec_frames.iter().position(|&s| s == frame)?;
    match c.robot {
        "psm" => module_cases!(psm, f, qs),
        "psm_classic" => module_cases!(psm_classic, f, qs),
        "ecm" => module_cases!(ecm, f, qs),
        "ecm_si" => module_cases!(ecm_si, f, qs),
        "mtml" => module_cases!(mtml, f, qs),
        "mtmr" => module_cases!(mtmr, f, qs),
        "psm_si" => module_cases!(psm_si, f, qs),
        "psm_si_physical" => module_cases!(psm_si_physical, f, qs),
        "ecm_si_physical" => module_cases!(ecm_si_physical, f, qs),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every compiled-in module has its cases: the list above and `poekin::generated::ALL`
    /// cannot drift apart.
    #[test]
    fn every_compiled_module_has_cases() {
        for c in &generated::ALL {
            let q: Vec<f64> = c
                .lower
                .iter()
                .zip(c.upper)
                .map(|(l, u)| 0.5 * (l + u))
                .collect();
            let cases = generated_cases(c, c.spec_frames[0], &[q])
                .unwrap_or_else(|| panic!("{}: no benchmark cases", c.robot));
            assert!(cases.len() >= 4, "{}", c.robot);
        }
    }
}

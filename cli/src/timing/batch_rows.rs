//! The batch cases (ns per configuration): the closure and frame APIs of [`poekin::batch`]
//! and the memory floor of their outputs, all writing one shared set of output buffers.

use std::hint::black_box;

use super::Case;
use poekin::Robot;

/// The output buffers of the batch cases (poses, space Jacobians), shared by them (they run
/// one at a time).
type BatchOut<const N: usize> = std::rc::Rc<std::cell::RefCell<BatchOutPair<N>>>;

/// What a [`BatchOut`] holds.
type BatchOutPair<const N: usize> = (
    Vec<nalgebra::Matrix4<f64>>,
    Vec<nalgebra::SMatrix<f64, 6, N>>,
);

thread_local! {
    /// The [`BatchOut`] that the last [`batch_out`] call made.
    static LAST_BATCH_OUT: std::cell::RefCell<Option<std::rc::Rc<dyn std::any::Any>>> =
        const { std::cell::RefCell::new(None) };
}

/// Output buffers for `n` configurations of `N` joints: the ones made last on this thread if
/// they have that size, else new ones (kept on the thread until a bench of another size
/// replaces them). Every batch row of one `poekin bench` (by-index and frame-function rows,
/// the `memory` row) then writes the same buffers, as a caller who reuses them would. With a
/// set per group of rows, a pass found its outputs evicted by the other sets' passes of the
/// round and paid for fetching every line back.
fn batch_out<const N: usize>(n: usize) -> BatchOut<N> {
    LAST_BATCH_OUT.with_borrow_mut(|last| {
        if let Some(out) = last
            .clone()
            .and_then(|a| a.downcast::<std::cell::RefCell<BatchOutPair<N>>>().ok())
            && out.borrow().0.len() == n
        {
            return out;
        }
        let out: BatchOut<N> = std::rc::Rc::new(std::cell::RefCell::new((
            vec![nalgebra::Matrix4::zeros(); n],
            vec![nalgebra::SMatrix::zeros(); n],
        )));
        *last = Some(out.clone());
        out
    })
}

/// The batch rows of one frame, ns per configuration of a batch of all `arrays` per pass:
/// `fk` and `fk_jacobian` through the closure API ([`poekin::batch::fk_batch`],
/// [`poekin::batch::Kernel::selected`], four lanes), engine `engines[0]`, then `frame`
/// through the frame API a default build uses ([`poekin::batch::fk_batch_frame`],
/// [`poekin::batch::Kernel::selected_for_frames`]: eight lanes on an AVX-512 CPU), engine
/// `engines[1]`. The closures are `Copy` so that each pass takes them by value, as a caller
/// of the batch API would (their `#[inline(always)]` then reaches the batch loop).
pub(crate) fn batch_cases<'a, const N: usize>(
    engines: [&'static str; 2],
    arrays: std::rc::Rc<Vec<[f64; N]>>,
    fk: impl Fn(&[poekin::batch::F64x4; N]) -> nalgebra::Matrix4<poekin::batch::F64x4> + Copy + 'a,
    fk_jacobian: impl Fn(
        &[poekin::batch::F64x4; N],
    ) -> (
        nalgebra::Matrix4<poekin::batch::F64x4>,
        nalgebra::SMatrix<poekin::batch::F64x4, 6, N>,
    ) + Copy
    + 'a,
    frame: impl poekin::batch::Frame<N> + 'a,
) -> Vec<Case<'a>> {
    use poekin::batch;
    use std::rc::Rc;
    let n = arrays.len();
    let out = batch_out::<N>(n);
    let frame = Rc::new(frame);
    let (a1, a2, a3, a4) = (arrays.clone(), arrays.clone(), arrays.clone(), arrays);
    let (o1, o2, o3, o4) = (out.clone(), out.clone(), out.clone(), out);
    let f3 = frame.clone();
    vec![
        Case::new(engines[0], "fk", n, move || {
            let (poses, _) = &mut *o1.borrow_mut();
            let _ = batch::fk_batch(fk, black_box(&a1[..]), poses);
            black_box(poses);
        })
        .per_configuration(),
        Case::new(engines[0], "fk_jacobian", n, move || {
            let (poses, jacobians) = &mut *o2.borrow_mut();
            let _ = batch::fk_jacobian_batch(fk_jacobian, black_box(&a2[..]), poses, jacobians);
            black_box(jacobians);
        })
        .per_configuration(),
        Case::new(engines[1], "fk", n, move || {
            let (poses, _) = &mut *o3.borrow_mut();
            let _ = batch::fk_batch_frame(&*f3, black_box(&a3[..]), poses);
            black_box(poses);
        })
        .per_configuration(),
        Case::new(engines[1], "fk_jacobian", n, move || {
            let (poses, jacobians) = &mut *o4.borrow_mut();
            let _ = batch::fk_jacobian_batch_frame(&*frame, black_box(&a4[..]), poses, jacobians);
            black_box(jacobians);
        })
        .per_configuration(),
    ]
}

/// The memory floor of the batch rows' FK + Jacobian: a pass writes what
/// [`poekin::batch::fk_jacobian_batch`] writes (a pose and a 6 x N Jacobian per
/// configuration, into buffers of their size) as zeros with libc's `memset`, and computes
/// nothing else; ns per configuration, engine `memory`, function
/// `store fk_jacobian`. Outputs larger than the core's L2 cache (10 000 configurations of
/// the classic PSM write 4.2 MB) cost the batch rows these stores as well.
pub(crate) fn batch_store_case<const N: usize>(n: usize) -> Case<'static> {
    let out = batch_out::<N>(n);
    Case::new("memory", "store fk_jacobian", n, move || {
        let (poses, jacobians) = &mut *out.borrow_mut();
        // SAFETY: both are plain f64 matrices, valid as all-zero bytes, and `n` long.
        // `write_bytes` is a libc `memset` (vector stores chosen for the CPU); a `fill` loop
        // had been compiled to 16-byte stores.
        unsafe {
            std::ptr::write_bytes(black_box(poses.as_mut_ptr()), 0, n);
            std::ptr::write_bytes(black_box(jacobians.as_mut_ptr()), 0, n);
        }
        black_box((poses, jacobians));
    })
    .per_configuration()
}

/// The batch of the classic PSM's `tool_tip` through its own frame functions, in
/// `#[inline(always)]` closures and `batch_frame!` (the forms that the SIMD builds of the
/// batch loop inline; the by-index dispatcher of [`super::generated_cases`]'s
/// batch rows is not inlined and runs the baseline build): `batch_cases` with engines
/// `simd_x4_fn` and `simd_frame_fn`. Empty for any other robot or frame.
pub fn classic_tool_tip_batch_cases(
    robot: &Robot,
    frame: usize,
    qs: &[Vec<f64>],
) -> Vec<Case<'static>> {
    use poekin::batch::F64x4;
    use poekin::generated::psm_classic as g;
    let m = robot.model();
    if m.robot != g::ROBOT || m.frames[frame].name != "tool_tip" {
        return Vec::new();
    }
    let Ok(arrays) = qs
        .iter()
        .map(|q| <[f64; g::N]>::try_from(q.as_slice()))
        .collect::<Result<Vec<_>, _>>()
    else {
        return Vec::new();
    };
    batch_cases(
        ["simd_x4_fn", "simd_frame_fn"],
        std::rc::Rc::new(arrays),
        #[inline(always)]
        |q: &[F64x4; g::N]| g::fk_tool_tip(q),
        #[inline(always)]
        |q: &[F64x4; g::N]| g::fk_jacobian_tool_tip(q),
        poekin::batch_frame!(g::N, g::fk_tool_tip, g::fk_jacobian_tool_tip),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::timing::{Per, run_interleaved};
    use std::rc::Rc;

    /// A case is per call unless made per configuration, and its row says which.
    #[test]
    fn rows_say_what_their_time_is_per() {
        let cases = vec![Case::new("a", "f", 1, || ()), batch_store_case::<6>(3)];
        assert_eq!(cases[1].per, Per::Configuration);
        let rows = run_interleaved(cases, 1, None);
        let per: Vec<Per> = rows.iter().map(|r| r.per).collect();
        assert_eq!(per, [Per::Call, Per::Configuration]);
    }

    /// The batch rows of one bench share their output buffers; another size gets its own.
    #[test]
    fn batch_rows_share_their_outputs() {
        let (a, b) = (batch_out::<6>(5), batch_out::<6>(5));
        assert!(Rc::ptr_eq(&a, &b));
        assert_eq!((a.borrow().0.len(), a.borrow().1.len()), (5, 5));
        let c = batch_out::<6>(7);
        assert!(!Rc::ptr_eq(&a, &c));
        assert_eq!(c.borrow().1.len(), 7);
        // Another joint count: other buffers, whatever the length.
        assert_eq!(batch_out::<7>(7).borrow().1.len(), 7);
        assert!(Rc::ptr_eq(&batch_out::<7>(7), &batch_out::<7>(7)));
    }
}

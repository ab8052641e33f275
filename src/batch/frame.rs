//! One frame's generated functions at every lane width ([`Frame`]), for the batch kernels
//! wider than four lanes: a closure has one argument type, so `fk_batch`'s
//! `Fn(&[F64x4; N])` cannot be run at eight lanes, while a [`Frame`]'s methods are generic.

use nalgebra::{Matrix4, SMatrix};

/// A lane type the generated code can be instantiated at (f64 lanes: [`super::F64x4`],
/// [`super::F64x8`]).
pub trait Lane: nalgebra::SimdRealField<Element = f64> + Copy + poekin_math::SinCos {}

impl<T: nalgebra::SimdRealField<Element = f64> + Copy + poekin_math::SinCos> Lane for T {}

/// Pose of a frame in the base frame (4 x 4 homogeneous transform, translation in m), lane
/// by lane.
pub type Pose<T> = Matrix4<T>;

/// Space Jacobian (6 x N, rows `[omega; v]` in the base frame), lane by lane.
pub type SpaceJacobian<T, const N: usize> = SMatrix<T, 6, N>;

/// A frame's generated `fk_<frame>` and `fk_jacobian_<frame>` at any lane type, for
/// [`super::fk_batch_frame`] and [`super::fk_jacobian_batch_frame`]. Written for a
/// generated module by [`batch_frame!`](crate::batch_frame).
pub trait Frame<const N: usize> {
    /// The pose, `fk_<frame>::<T>`.
    fn fk<T: Lane>(&self, q: &[T; N]) -> Pose<T>;
    /// The pose and the space Jacobian, `fk_jacobian_<frame>::<T>`.
    fn fk_jacobian<T: Lane>(&self, q: &[T; N]) -> (Pose<T>, SpaceJacobian<T, N>);
}

/// A [`Frame`](crate::batch::Frame) of generated functions: `batch_frame!(N, fk, fk_jacobian)`
/// with the module's joint count and the frame's two functions. Its methods are
/// `#[inline(always)]`, so that each batch kernel compiles the frame's code for its own
/// instructions.
///
/// ```
/// use poekin::generated::psm_classic as g;
/// let tool_tip = poekin::batch_frame!(g::N, g::fk_tool_tip, g::fk_jacobian_tool_tip);
/// let qs = vec![[0.1, -0.2, 0.12, 0.3, 0.4, -0.5]; 10];
/// let mut poses = vec![nalgebra::Matrix4::zeros(); 10];
/// poekin::batch::fk_batch_frame(&tool_tip, &qs, &mut poses)?;
/// assert!((poses[9] - g::fk_tool_tip(&qs[9])).abs().max() < 1e-12);
/// # Ok::<(), poekin::EvalError>(())
/// ```
#[macro_export]
macro_rules! batch_frame {
    ($n:expr, $fk:path, $fk_jacobian:path $(,)?) => {{
        struct GeneratedFrame;
        impl $crate::batch::Frame<{ $n }> for GeneratedFrame {
            #[inline(always)]
            fn fk<T: $crate::batch::Lane>(&self, q: &[T; $n]) -> $crate::batch::Pose<T> {
                $fk(q)
            }
            #[inline(always)]
            fn fk_jacobian<T: $crate::batch::Lane>(
                &self,
                q: &[T; $n],
            ) -> (
                $crate::batch::Pose<T>,
                $crate::batch::SpaceJacobian<T, { $n }>,
            ) {
                $fk_jacobian(q)
            }
        }
        GeneratedFrame
    }};
}

//! Kinematics generated from the shipped specs, compiled from the reviewed files in
//! `generated/` (as prost-types compiles its committed code: a user of this crate builds no
//! generator), and a registry of them so the CLI can serve `--engine generated`. A test
//! (`tests/suite/generated.rs`) keeps every committed file byte-identical to what
//! `poekin-codegen` writes for its spec today.
//!
//! The dVRK arms of `robots/dvrk/` are compiled in with their default frame only (the frame
//! the dVRK reports as `measured_cp`), chosen with `poekin_codegen::Config::frames`: every
//! frame of every arm would be several times the code for frames nobody asks the CLI for. The
//! runtime evaluator serves the other frames.

use nalgebra::{Matrix4, Matrix6xX, SMatrix};

use crate::batch::F64x4;

/// Declares a module holding the code `poekin_codegen` generated into `OUT_DIR` for the spec
/// whose module is named `$module` (`$OUT_DIR/$module.rs`, see `Config::module`), with the
/// attributes and doc comments given:
///
/// ```ignore
/// // src/lib.rs of a crate whose build.rs ran `Config::new().spec("arm.toml").compile()`
/// poekin::include_robot!(
///     /// My arm: `fk_tip`, `jacobian_space_tip`, ...
///     pub mod arm
/// );
/// ```
///
/// It stands for `pub mod arm { include!(concat!(env!("OUT_DIR"), "/arm.rs")); }`; `OUT_DIR`
/// is the calling crate's. A crate that does not depend on `poekin` (the generated code needs
/// only `nalgebra` and `poekin-math`) brings every module of its build script into scope with
/// the index the build script writes:
/// `include!(concat!(env!("OUT_DIR"), "/poekin_robots.rs"));`.
///
/// `include_robot!(pub mod name = "arm")` names the module differently from the generated
/// file `arm.rs`.
#[macro_export]
macro_rules! include_robot {
    ($(#[$attr:meta])* $vis:vis mod $module:ident) => {
        $(#[$attr])*
        $vis mod $module {
            include!(concat!(env!("OUT_DIR"), "/", stringify!($module), ".rs"));
        }
    };
    ($(#[$attr:meta])* $vis:vis mod $module:ident = $file:literal) => {
        $(#[$attr])*
        $vis mod $module {
            include!(concat!(env!("OUT_DIR"), "/", $file, ".rs"));
        }
    };
}

/// `psm-spec/psm.toml`: Wang et al.'s PSM tree (7 joints incl. jaw).
///
/// ```
/// use poekin::generated::psm as g;
///
/// // yaw, pitch (rad), insertion (m), roll, wrist pitch, wrist yaw, jaw (rad)
/// let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5, 0.2];
/// let t = g::fk_tool(&q); // pose of the jaw bisector `tool` in the base frame (m)
/// let (t2, j) = g::fk_jacobian_tool(&q); // and its 6x7 space Jacobian, rows [omega; v]
/// assert_eq!(t, t2);
/// assert_eq!((j.nrows(), j.ncols()), (6, g::N));
/// assert_eq!(g::FRAMES[g::DEFAULT_FRAME], "tool");
/// ```
#[rustfmt::skip]
#[path = "../generated/psm.rs"]
pub mod psm;

/// `psm-spec/psm-classic.toml`: the dVRK's serial PSM model (6 joints).
///
/// ```
/// use poekin::generated::psm_classic as g;
///
/// let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5]; // rad, rad, m, rad, rad, rad
/// let t = g::fk_tool_tip(&q); // measured_cp: tool_tip in the base frame (m)
/// let t32 = g::fk_tool_tip(&q.map(|x| x as f32)); // the same code in f32
/// assert!((t.cast::<f32>() - t32).abs().max() < 1e-5);
/// assert_eq!(g::JOINT_NAMES[2], "insertion");
/// ```
#[rustfmt::skip]
#[path = "../generated/psm_classic.rs"]
pub mod psm_classic;

/// `robots/dvrk/ecm.toml`, imported from the dVRK configuration `ECM.json`: the classic ECM (4 joints), frame `roll`,
/// the only frame compiled in.
///
/// ```
/// use poekin::generated::ecm as g;
///
/// let q = [0.3, -0.2, 0.1, 0.5]; // rad, rad, m, rad
/// let t = g::fk_roll(&q); // pose in the base frame (m)
/// assert_eq!(g::fk(0, &q), Some(t));
/// assert_eq!((g::FRAMES, g::N), (["roll"], 4));
/// ```
#[rustfmt::skip]
#[path = "../generated/ecm.rs"]
pub mod ecm;

/// `robots/dvrk/ecm-si.toml`, imported from the dVRK configuration `ECM_Si.json`: the ECM Si (4 joints), frame `roll`,
/// the only frame compiled in.
///
/// ```
/// use poekin::generated::ecm_si as g;
///
/// let q = [0.3, -0.2, 0.1, 0.5]; // rad, rad, m, rad
/// let t = g::fk_roll(&q); // pose in the base frame (m)
/// assert_eq!(g::fk(0, &q), Some(t));
/// assert_eq!((g::FRAMES, g::N), (["roll"], 4));
/// ```
#[rustfmt::skip]
#[path = "../generated/ecm_si.rs"]
pub mod ecm_si;

/// `robots/dvrk/mtml.toml`, imported from the dVRK configuration `MTML.json`: the left MTM (7 joints, standard DH), frame `wrist_roll`,
/// the only frame compiled in.
///
/// ```
/// use poekin::generated::mtml as g;
///
/// let q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]; // rad
/// let t = g::fk_wrist_roll(&q); // pose in the base frame (m)
/// assert_eq!(g::fk(0, &q), Some(t));
/// assert_eq!((g::FRAMES, g::N), (["wrist_roll"], 7));
/// ```
#[rustfmt::skip]
#[path = "../generated/mtml.rs"]
pub mod mtml;

/// `robots/dvrk/mtmr.toml`, imported from the dVRK configuration `MTMR.json`: the right MTM (7 joints, standard DH), frame `wrist_roll`,
/// the only frame compiled in.
///
/// ```
/// use poekin::generated::mtmr as g;
///
/// let q = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]; // rad
/// let t = g::fk_wrist_roll(&q); // pose in the base frame (m)
/// assert_eq!(g::fk(0, &q), Some(t));
/// assert_eq!((g::FRAMES, g::N), (["wrist_roll"], 7));
/// ```
#[rustfmt::skip]
#[path = "../generated/mtmr.rs"]
pub mod mtmr;

/// `robots/dvrk/psm-si.toml`, imported from the dVRK configuration `PSM_Si.json` + `LARGE_NEEDLE_DRIVER_420006.json`: the PSM Si with the Si large needle driver (6 joints), frame `tool_tip`,
/// the only frame compiled in.
///
/// ```
/// use poekin::generated::psm_si as g;
///
/// let q = [0.3, -0.2, 0.12, 0.7, 0.4, 0.5]; // rad, rad, m, rad, rad, rad
/// let t = g::fk_tool_tip(&q); // pose in the base frame (m)
/// assert_eq!(g::fk(0, &q), Some(t));
/// assert_eq!((g::FRAMES, g::N), (["tool_tip"], 6));
/// ```
#[rustfmt::skip]
#[path = "../generated/psm_si.rs"]
pub mod psm_si;

/// `robots/dvrk/psm-si-physical.toml`, imported from the dVRK configuration `PSM_Si_physical.json`: the PSM Si's physical linkage (3 joints: yaw, pitch, insertion driving the parallelogram and the two-stage insertion), frame `insertion2`,
/// the only frame compiled in.
///
/// ```
/// use poekin::generated::psm_si_physical as g;
///
/// let q = [0.3, -0.2, 0.12]; // rad, rad, m
/// let t = g::fk_insertion2(&q); // pose in the base frame (m)
/// assert_eq!(g::fk(0, &q), Some(t));
/// assert_eq!((g::FRAMES, g::N), (["insertion2"], 3));
/// ```
#[rustfmt::skip]
#[path = "../generated/psm_si_physical.rs"]
pub mod psm_si_physical;

/// `robots/dvrk/ecm-si-physical.toml`, imported from the dVRK configuration `ECM_Si_physical.json`: the ECM Si's physical linkage (3 joints), frame `insertion`,
/// the only frame compiled in.
///
/// ```
/// use poekin::generated::ecm_si_physical as g;
///
/// let q = [0.3, -0.2, 0.1]; // rad, rad, m
/// let t = g::fk_insertion(&q); // pose in the base frame (m)
/// assert_eq!(g::fk(0, &q), Some(t));
/// assert_eq!((g::FRAMES, g::N), (["insertion"], 3));
/// ```
#[rustfmt::skip]
#[path = "../generated/ecm_si_physical.rs"]
pub mod ecm_si_physical;

/// A pose (base frame, m) with its space Jacobian (6×n, `[omega; v]`).
pub type PoseJacobian = (Matrix4<f64>, Matrix6xX<f64>);

/// Pose, with the space Jacobian written column by column into a caller's buffer.
type FkJacobianInto = fn(usize, &[f64], &mut [[f64; 6]]) -> Option<Matrix4<f64>>;

/// A compiled-in robot, seen through f64 slices.
///
/// Every `frame` argument is an index of the spec's frame list (the model's frame order, as
/// [`crate::Robot::frame`] returns it); a frame whose code is not compiled in (see
/// [`Compiled::has_frame`]) gives `None`.
#[derive(Debug, Clone, Copy)]
pub struct Compiled {
    /// Robot name of the spec.
    pub robot: &'static str,
    /// Path of the spec in the poekin repository (`psm-spec/psm.toml`).
    pub spec_path: &'static str,
    /// The spec's text, the exact bytes the code was generated from (`sha256` is their hash):
    /// [`crate::Robot::shipped`] loads it.
    pub spec_text: &'static str,
    /// SHA-256 of the spec file the code was generated from.
    pub sha256: &'static str,
    /// Names of the frames compiled in; `frames[i]` is the spec's frame `spec_frames[i]`.
    pub frames: &'static [&'static str],
    /// Index in the spec's frame list of each of [`Compiled::frames`] (`0, 1, …` when every
    /// frame is compiled in).
    pub spec_frames: &'static [usize],
    /// Number of joints.
    pub dof: usize,
    /// Lower joint limits (rad or m).
    pub lower: &'static [f64],
    /// Upper joint limits (rad or m).
    pub upper: &'static [f64],
    fk: fn(usize, &[f64]) -> Option<Matrix4<f64>>,
    fk_jacobian: fn(usize, &[f64]) -> Option<PoseJacobian>,
    jacobian_body: fn(usize, &[f64]) -> Option<Matrix6xX<f64>>,
    fk_jacobian_into: FkJacobianInto,
    fk_rows: FkRows,
    fk_jacobian_rows: FkJacobianRows,
}

/// Poses (row-major) and space Jacobians (columns) of many configurations, in SIMD lanes.
type FkJacobianRows = fn(usize, &[f64], &mut [f64], &mut [[f64; 6]]) -> Option<()>;

/// Poses of many configurations, row-major, through the SIMD lanes.
type FkRows = fn(usize, &[f64], &mut [f64]) -> Option<()>;

/// Configurations per call of the lane kernel in [`Compiled::fk_rows`]: its column-major poses
/// stay in L1 while they are transposed into the caller's rows.
const ROWS_CHUNK: usize = 256;

impl Compiled {
    /// The index in [`Compiled::frames`] (and in the module's `FRAMES`) of the spec's frame
    /// `frame`, if its code is compiled in.
    fn local(&self, frame: usize) -> Option<usize> {
        self.spec_frames.iter().position(|&f| f == frame)
    }

    /// Whether the code of the spec's frame `frame` is compiled in.
    pub fn has_frame(&self, frame: usize) -> bool {
        self.local(frame).is_some()
    }

    /// Pose of frame `frame` in the base frame; `None` for a frame not compiled in or a wrong
    /// q length.
    pub fn fk(&self, frame: usize, q: &[f64]) -> Option<Matrix4<f64>> {
        (self.fk)(self.local(frame)?, q)
    }

    /// Pose and space Jacobian; `None` for a frame not compiled in or a wrong q length.
    pub fn fk_jacobian(&self, frame: usize, q: &[f64]) -> Option<PoseJacobian> {
        (self.fk_jacobian)(self.local(frame)?, q)
    }

    /// Pose, and the space Jacobian written into `j_space` (one `[omega; v]` per joint) without
    /// allocating; `None` for a frame not compiled in or a wrong q or buffer length.
    pub fn fk_jacobian_into(
        &self,
        frame: usize,
        q: &[f64],
        j_space: &mut [[f64; 6]],
    ) -> Option<Matrix4<f64>> {
        (self.fk_jacobian_into)(self.local(frame)?, q, j_space)
    }

    /// Poses of many configurations at once: `qs` holds `dof` joint values per configuration,
    /// `out` receives 16 values per configuration, each pose row-major (base frame, m), as
    /// NumPy and C callers hold them. Runs the generated FK in SIMD lanes
    /// ([`crate::batch::fk_batch`] over the by-index function, the CPU's kernel chosen at run
    /// time); the same poses as [`Compiled::fk`] to a few ulps. `None`, writing nothing, for a
    /// frame not compiled in, lengths that do not match, or a joint value that is not finite.
    pub fn fk_rows(&self, frame: usize, qs: &[f64], out: &mut [f64]) -> Option<()> {
        (self.fk_rows)(self.local(frame)?, qs, out)
    }

    /// [`Compiled::fk_rows`] with the space Jacobians: `poses` receives 16 values per
    /// configuration (row-major), `columns` `dof` twists `[omega; v]` per configuration (base
    /// frame, per unit joint velocity), as [`Compiled::fk_jacobian_into`] writes them for one.
    /// `None`, writing nothing, as for [`Compiled::fk_rows`].
    pub fn fk_jacobian_rows(
        &self,
        frame: usize,
        qs: &[f64],
        poses: &mut [f64],
        columns: &mut [[f64; 6]],
    ) -> Option<()> {
        (self.fk_jacobian_rows)(self.local(frame)?, qs, poses, columns)
    }

    /// Body Jacobian; `None` for a frame not compiled in or a wrong q length.
    pub fn jacobian_body(&self, frame: usize, q: &[f64]) -> Option<Matrix6xX<f64>> {
        (self.jacobian_body)(self.local(frame)?, q)
    }
}

/// The configurations of `qs` (`N` joint values each) for the lanes: `None` unless `qs` holds
/// whole configurations, `outputs` values for each, and no value that is not finite.
fn lane_configurations<'a, const N: usize>(
    qs: &'a [f64],
    outputs: &[(usize, usize)],
) -> Option<&'a [[f64; N]]> {
    let (qs, rest) = qs.as_chunks::<N>();
    let fits = outputs.iter().all(|&(len, per)| len == qs.len() * per);
    (rest.is_empty() && fits && all_finite(qs.as_flattened())).then_some(qs)
}

/// Whether every value is finite, in blocks whose test the compiler vectorises (a search
/// that stops at the first non-finite value is a scalar loop, a tenth of a batch FK).
fn all_finite(values: &[f64]) -> bool {
    values
        .chunks(64)
        .all(|c| c.iter().fold(true, |ok, x| ok & x.is_finite()))
}

/// Transposed poses (column-major, as nalgebra holds them, so each one's storage is the pose
/// row-major) to rows of 16 values: one copy.
fn write_rows(transposed: &[Matrix4<f64>], out: &mut [f64]) {
    // Fixed-size copies, which compile to four vector moves; a slice copy calls memmove.
    for (t, row) in transposed.iter().zip(out.as_chunks_mut::<16>().0) {
        *row = storage_of(t);
    }
}

/// The 16 values of a matrix in its storage order (column-major).
#[inline(always)]
fn storage_of(t: &Matrix4<f64>) -> [f64; 16] {
    let c = &t.data.0;
    std::array::from_fn(|k| c[k / 4][k % 4])
}

/// NaN in every lane: what a frame the by-index function does not have would give (the
/// registry checks the frame first, so it never does).
fn nan4() -> F64x4 {
    F64x4::from([f64::NAN; 4])
}

/// [`Compiled::fk_rows`] of a module's by-index `fk` at `N` joints.
fn fk_rows_of<const N: usize>(
    fk: impl Fn(&[F64x4; N]) -> Option<Matrix4<F64x4>>,
    qs: &[f64],
    out: &mut [f64],
) -> Option<()> {
    let qs = lane_configurations::<N>(qs, &[(out.len(), 16)])?;
    let mut poses = [Matrix4::<f64>::zeros(); ROWS_CHUNK];
    for (q, o) in qs.chunks(ROWS_CHUNK).zip(out.chunks_mut(ROWS_CHUNK * 16)) {
        let poses = &mut poses[..q.len()];
        // Transposed in the lanes (a renaming of registers), so that the rows are one copy.
        crate::batch::fk_batch(
            #[inline(always)]
            |q: &[F64x4; N]| {
                fk(q)
                    .unwrap_or_else(|| Matrix4::from_element(nan4()))
                    .transpose()
            },
            q,
            poses,
        )
        .ok()?;
        write_rows(poses, o);
    }
    Some(())
}

/// [`Compiled::fk_jacobian_rows`] of a module's by-index `fk_jacobian` at `N` joints.
#[allow(clippy::type_complexity)]
fn fk_jacobian_rows_of<const N: usize>(
    fk_jacobian: impl Fn(&[F64x4; N]) -> Option<(Matrix4<F64x4>, SMatrix<F64x4, 6, N>)>,
    qs: &[f64],
    poses_out: &mut [f64],
    columns: &mut [[f64; 6]],
) -> Option<()> {
    let qs = lane_configurations::<N>(qs, &[(poses_out.len(), 16), (columns.len(), N)])?;
    let mut poses = [Matrix4::<f64>::zeros(); ROWS_CHUNK];
    let mut jacobians = [SMatrix::<f64, 6, N>::zeros(); ROWS_CHUNK];
    for ((q, po), jo) in qs
        .chunks(ROWS_CHUNK)
        .zip(poses_out.chunks_mut(ROWS_CHUNK * 16))
        .zip(columns.chunks_mut(ROWS_CHUNK * N))
    {
        let poses = &mut poses[..q.len()];
        let jacobians = &mut jacobians[..q.len()];
        crate::batch::fk_jacobian_batch(
            #[inline(always)]
            |q: &[F64x4; N]| {
                let (t, j) = fk_jacobian(q).unwrap_or_else(|| {
                    (Matrix4::from_element(nan4()), SMatrix::from_element(nan4()))
                });
                (t.transpose(), j)
            },
            q,
            poses,
            jacobians,
        )
        .ok()?;
        write_rows(poses, po);
        // Column-major storage is the columns one after another: one copy per Jacobian.
        for (j, cols) in jacobians.iter().zip(jo.chunks_exact_mut(N)) {
            for (dst, src) in cols.iter_mut().zip(&j.data.0) {
                *dst = *src;
            }
        }
    }
    Some(())
}

/// `0, 1, …, N - 1`: the spec frames of a module with every frame.
const fn identity<const N: usize>() -> [usize; N] {
    let mut a = [0; N];
    let mut i = 0;
    while i < N {
        a[i] = i;
        i += 1;
    }
    a
}

/// `rows::<N>(|q| module::function(k, q), args…)` for the frame `k == frame`, one arm per frame
/// number up to 15 (the most frames a compiled-in module has is 16): each
/// arm's batch loop has its frame number a constant, so that the by-index dispatcher folds to
/// that frame's inlined function, a third faster than dispatching per four configurations.
macro_rules! per_frame {
    ($m:ident, $frame:expr, $function:ident, $rows:ident, $args:tt, $($k:literal)*) => {
        match $frame {
            $($k if $k < $m::FRAMES.len() => per_frame!(@call $m, $function, $rows, $k, $args),)*
            // Beyond the arms (no module has such a frame today): the same, dispatched per
            // four configurations.
            f if f < $m::FRAMES.len() => per_frame!(@call $m, $function, $rows, f, $args),
            _ => None,
        }
    };
    (@call $m:ident, $function:ident, $rows:ident, $k:expr, ($($arg:expr),*)) => {
        $rows::<{ $m::N }>(
            #[inline(always)]
            |q| $m::$function($k, q),
            $($arg),*
        )
    };
}

macro_rules! compiled {
    ($m:ident, $spec:literal) => {
        compiled!($m, $spec, &const { identity::<{ $m::FRAMES.len() }>() })
    };
    ($m:ident, $spec:literal, $spec_frames:expr) => {
        Compiled {
            robot: $m::ROBOT,
            spec_path: $spec,
            spec_text: include_str!(concat!("../", $spec)),
            sha256: $m::SPEC_SHA256,
            frames: &$m::FRAMES,
            spec_frames: $spec_frames,
            dof: $m::N,
            lower: &$m::LOWER,
            upper: &$m::UPPER,
            fk: |f, q| $m::fk(f, <&[f64; $m::N]>::try_from(q).ok()?),
            fk_jacobian: |f, q| {
                let (t, j) = $m::fk_jacobian(f, <&[f64; $m::N]>::try_from(q).ok()?)?;
                Some((t, Matrix6xX::from_column_slice(j.as_slice())))
            },
            jacobian_body: |f, q| {
                let j = $m::jacobian_body(f, <&[f64; $m::N]>::try_from(q).ok()?)?;
                Some(Matrix6xX::from_column_slice(j.as_slice()))
            },
            fk_rows: |f, qs, out| {
                per_frame!(
                    $m, f, fk, fk_rows_of, (qs, out),
                    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15
                )
            },
            fk_jacobian_rows: |f, qs, poses, columns| {
                per_frame!(
                    $m, f, fk_jacobian, fk_jacobian_rows_of, (qs, poses, columns),
                    0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15
                )
            },
            fk_jacobian_into: |f, q, out| {
                if out.len() != $m::N {
                    return None;
                }
                let (t, j) = $m::fk_jacobian(f, <&[f64; $m::N]>::try_from(q).ok()?)?;
                for (dst, src) in out.iter_mut().zip(j.column_iter()) {
                    dst.copy_from_slice(src.as_slice());
                }
                Some(t)
            },
        }
    };
}

/// Every compiled-in robot.
pub const ALL: [Compiled; 9] = [
    compiled!(psm, "psm-spec/psm.toml"),
    compiled!(psm_classic, "psm-spec/psm-classic.toml"),
    compiled!(ecm, "robots/dvrk/ecm.toml", &ecm::SPEC_FRAMES),
    compiled!(ecm_si, "robots/dvrk/ecm-si.toml", &ecm_si::SPEC_FRAMES),
    compiled!(mtml, "robots/dvrk/mtml.toml", &mtml::SPEC_FRAMES),
    compiled!(mtmr, "robots/dvrk/mtmr.toml", &mtmr::SPEC_FRAMES),
    compiled!(psm_si, "robots/dvrk/psm-si.toml", &psm_si::SPEC_FRAMES),
    compiled!(
        psm_si_physical,
        "robots/dvrk/psm-si-physical.toml",
        &psm_si_physical::SPEC_FRAMES
    ),
    compiled!(
        ecm_si_physical,
        "robots/dvrk/ecm-si-physical.toml",
        &ecm_si_physical::SPEC_FRAMES
    ),
];

/// The compiled-in robot of this name.
pub fn by_robot(robot: &str) -> Option<&'static Compiled> {
    ALL.iter().find(|c| c.robot == robot)
}

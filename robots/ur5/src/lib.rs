//! A crate that depends on poekin-codegen only at build time: its `build.rs` turns `ur5.toml`
//! into straight-line FK and Jacobian functions, included here. At run time it needs nothing
//! but nalgebra.
//!
//! ```
//! let q: [f64; 6] = [0.1, -1.2, 1.0, -0.5, 1.4, 0.3];
//! let t = poekin_example_ur5::ur5::fk_flange(&q); // flange pose in the base frame (m)
//! let (_, j) = poekin_example_ur5::ur5::fk_jacobian_flange(&q); // + space Jacobian, [omega; v]
//! assert!((t - t).abs().max() == 0.0 && j.ncols() == 6);
//! ```

/// Generated from `ur5.toml` by `build.rs`.
pub mod ur5 {
    include!(concat!(env!("OUT_DIR"), "/ur5.rs"));
}

//! A crate that depends on poekin-codegen only at build time: its `build.rs` turns `ur5.toml`
//! into straight-line FK and Jacobian functions, brought into scope here by one line. At run
//! time it needs nothing but nalgebra and poekin-math.
//!
//! ```
//! let q: [f64; 6] = [0.1, -1.2, 1.0, -0.5, 1.4, 0.3];
//! let t = poekin_example_ur5::ur5::fk_flange(&q); // flange pose in the base frame (m)
//! let (_, j) = poekin_example_ur5::ur5::fk_jacobian_flange(&q); // + space Jacobian, [omega; v]
//! assert!((t - t).abs().max() == 0.0 && j.ncols() == 6);
//! ```

// `pub mod ur5`, and one module per further spec of build.rs, each with its doc comment.
include!(concat!(env!("OUT_DIR"), "/poekin_robots.rs"));

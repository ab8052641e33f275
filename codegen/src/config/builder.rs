//! [`Config`]: the builder a `build.rs` configures and compiles.

use std::path::{Path, PathBuf};

use super::generate::generate;
use super::output::{INDEX_STEM, file_name, index_source, write_if_changed};
use super::{Error, SpecOptions, SpecSource};

/// Configures code generation from a `build.rs`.
///
/// ```
/// # fn main() -> Result<(), Box<dyn std::error::Error>> {
/// // A one-joint arm: a revolute shoulder and a tip 0.3 m along its x axis.
/// let spec = r#"
/// format_version = 1
/// robot = "arm"
/// default_frame = "tip"
/// [[joints]]
/// name = "shoulder"
/// kind = "revolute"
/// lower = -1.5
/// upper = 1.5
/// [dh]
/// convention = "modified"
/// [[dh.rows]]
/// name = "link1"
/// parent = "base"
/// kind = "revolute"
/// drive = { shoulder = 1 }
/// [[dh.rows]]
/// name = "tip"
/// parent = "link1"
/// kind = "fixed"
/// a = 0.3
/// "#;
/// let dir = std::env::temp_dir().join(format!("poekin-doc-config-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// std::fs::write(dir.join("arm.toml"), spec)?;
///
/// // In a build.rs: `Config::new().spec("arm.toml").compile()?` writes $OUT_DIR/arm.rs.
/// let written = poekin_codegen::Config::new()
///     .spec(dir.join("arm.toml"))
///     .out_dir(&dir)
///     .rerun_if_changed(false)
///     .compile()?;
/// assert_eq!(written, [dir.join("arm.rs")]);
/// let code = std::fs::read_to_string(&written[0])?;
/// assert!(code.contains("pub fn fk_tip<T: ::nalgebra::SimdRealField + Copy"));
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok(())
/// # }
/// ```
#[derive(Debug, Clone, Default)]
pub struct Config {
    specs: Vec<(PathBuf, SpecOptions)>,
    out_dir: Option<PathBuf>,
    rerun: bool,
    /// Off by default, i.e. the fast sin/cos is on (so that `Config::default()` agrees).
    plain_sin_cos: bool,
    /// Off by default, i.e. the cross-check is on.
    no_cross_check: bool,
    /// `None`: [`poekin_model::check::DEFAULT_TOLERANCE`].
    tolerance: Option<f64>,
    /// A per-spec setting given before any spec.
    misuse: Option<&'static str>,
}

impl Config {
    /// A configuration with no specs that prints `cargo:rerun-if-changed` lines.
    pub fn new() -> Config {
        Config {
            rerun: true,
            ..Config::default()
        }
    }

    /// Whether sines and cosines call `poekin_math::SinCos::sin_cos_fast` (default on: one
    /// range reduction for both, within 1 ulp, about twice as fast as `f64::sin_cos`; the crate
    /// using the code then depends on `poekin-math`, and the functions' type parameter gets the
    /// bound `T: poekin_math::SinCos`). Off: nalgebra's `SimdComplexField::simd_sin_cos`, and
    /// the code needs only `nalgebra`.
    pub fn fast_sin_cos(&mut self, on: bool) -> &mut Config {
        self.plain_sin_cos = !on;
        self
    }

    /// Whether to cross-check each spec's two models before generating code (default on).
    ///
    /// A spec with a `[dh]` table states its robot twice: as screws and home poses (from which
    /// the code is generated) and as DH rows. For every generated frame that has a DH row of
    /// the same name, both poses are evaluated at deterministic configurations within the
    /// joint limits (the limit corners, the midpoint and 64 fixed pseudo-random draws); a
    /// disagreement above the tolerance ([`Config::cross_check_tolerance`]) fails with
    /// [`Error::ModelsDisagree`], naming the spec, the frame and the size (m and rad).
    ///
    /// It is on by default because a disagreement is always a spec error (a sign, an axis, a
    /// home pose) that would otherwise compile into silently wrong code, and it is cheap (a few
    /// hundred small matrix products per frame, far less than generating the code). Specs
    /// without a `[dh]` table, and frames without a DH row of their name, are not compared.
    pub fn cross_check(&mut self, on: bool) -> &mut Config {
        self.no_cross_check = !on;
        self
    }

    /// Tolerance of [`Config::cross_check`], in m for positions and rad for rotations
    /// (default [`poekin_model::check::DEFAULT_TOLERANCE`], 1e-9). A NaN or negative tolerance fails
    /// every comparison.
    pub fn cross_check_tolerance(&mut self, tolerance: f64) -> &mut Config {
        self.tolerance = Some(tolerance);
        self
    }

    fn cross_check_setting(&self) -> Option<f64> {
        (!self.no_cross_check).then(|| {
            self.tolerance
                .unwrap_or(poekin_model::check::DEFAULT_TOLERANCE)
        })
    }

    /// The source [`Config::compile`] would write for `spec` (every frame, the module named
    /// after the robot), without I/O.
    pub fn generate_to_string(&self, spec: &SpecSource) -> Result<String, Error> {
        self.generate_to_string_with(spec, &SpecOptions::new())
    }

    /// The source [`Config::compile`] would write for `spec` with per-spec `options`, without
    /// I/O. The cross-check runs as in [`Config::compile`].
    pub fn generate_to_string_with(
        &self,
        spec: &SpecSource,
        options: &SpecOptions,
    ) -> Result<String, Error> {
        generate(
            spec,
            !self.plain_sin_cos,
            options,
            self.cross_check_setting(),
        )
        .map(|o| o.code)
    }

    /// Adds a spec file (path relative to the crate being built), with every frame and the
    /// module named after the robot until [`Config::frames`] or [`Config::module`] say
    /// otherwise.
    pub fn spec(&mut self, path: impl AsRef<Path>) -> &mut Config {
        self.spec_with(path, SpecOptions::new())
    }

    /// Adds a spec file with its settings.
    pub fn spec_with(&mut self, path: impl AsRef<Path>, options: SpecOptions) -> &mut Config {
        self.specs.push((path.as_ref().to_path_buf(), options));
        self
    }

    /// Generates functions only for these frames of the spec added last (default: every
    /// frame). Each name must be a frame of the spec ([`Error::UnknownFrame`] otherwise, naming
    /// the spec and the frame), and the spec's default frame must be among them. The module's
    /// `FRAMES` keep the spec's order whatever the order given here, and its `SPEC_FRAMES`
    /// gives each one's index in the spec's full frame list. A selected frame's functions
    /// compute what they compute in the full module (a frame whose code would be composed
    /// from an ancestor's function uses a selected ancestor, or is written out in full).
    pub fn frames<S: Into<String>>(&mut self, frames: impl IntoIterator<Item = S>) -> &mut Config {
        let frames: Vec<String> = frames.into_iter().map(Into::into).collect();
        match self.specs.last_mut() {
            Some((_, o)) => o.frames = Some(frames),
            None => self.misuse = self.misuse.or(Some("frames")),
        }
        self
    }

    /// Names the module of the spec added last: its output file is `<module>.rs` and the index
    /// `poekin_robots.rs` declares `pub mod <module>` (default: the spec's robot name). Two
    /// specs of one robot in one crate need two names; two specs with one module name are
    /// [`Error::DuplicateModule`]. The name must be a lower-case Rust identifier and not a
    /// keyword ([`Error::BadModule`]).
    pub fn module(&mut self, module: impl Into<String>) -> &mut Config {
        let module = module.into();
        match self.specs.last_mut() {
            Some((_, o)) => o.module = Some(module),
            None => self.misuse = self.misuse.or(Some("module")),
        }
        self
    }

    /// Generates only the kinematics of the spec added last, even if it has a `[dynamics]`
    /// section (whose inverse dynamics and regressor are generated by default); its bodies'
    /// frames then need not be among [`Config::frames`]. The spec is still validated whole.
    pub fn kinematics_only(&mut self) -> &mut Config {
        match self.specs.last_mut() {
            Some((_, o)) => o.kinematics_only = true,
            None => self.misuse = self.misuse.or(Some("kinematics_only")),
        }
        self
    }

    /// Writes into `dir` instead of `$OUT_DIR`.
    pub fn out_dir(&mut self, dir: impl AsRef<Path>) -> &mut Config {
        self.out_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// Whether to print `cargo:rerun-if-changed` for each spec and for `build.rs` (default on).
    pub fn rerun_if_changed(&mut self, on: bool) -> &mut Config {
        self.rerun = on;
        self
    }

    /// Generates `<module>.rs` for every spec into the output directory, and the index
    /// `poekin_robots.rs` that declares them all, so that one line brings every module into
    /// scope:
    ///
    /// ```ignore
    /// include!(concat!(env!("OUT_DIR"), "/poekin_robots.rs"));
    /// ```
    ///
    /// (or, in a crate that depends on `poekin`, `poekin::include_robot!(pub mod psm);` for one
    /// module with attributes and docs of its own). Every spec is validated, cross-checked and
    /// generated before anything is written; a file is rewritten only when its content changed.
    /// Returns the paths of the modules written or kept (not the index).
    pub fn compile(&self) -> Result<Vec<PathBuf>, Error> {
        if let Some(setting) = self.misuse {
            return Err(Error::NoSpec { setting });
        }
        let dir = match &self.out_dir {
            Some(d) => d.clone(),
            None => PathBuf::from(std::env::var_os("OUT_DIR").ok_or(Error::NoOutDir)?),
        };
        if self.rerun {
            // Any rerun-if-changed line turns off Cargo's default rescan of the package, so
            // the build script itself must be named too.
            println!("cargo:rerun-if-changed=build.rs");
        }
        let mut outputs = Vec::new();
        let mut modules: std::collections::BTreeMap<String, (String, bool)> =
            std::collections::BTreeMap::new();
        let mut index = Vec::new();
        for (path, options) in &self.specs {
            if self.rerun {
                println!("cargo:rerun-if-changed={}", path.display());
            }
            let spec = SpecSource::read(path)?;
            let out = generate(
                &spec,
                !self.plain_sin_cos,
                options,
                self.cross_check_setting(),
            )?;
            let named = options.module.is_some();
            if let Some((first, first_named)) =
                modules.insert(out.module.clone(), (spec.name.clone(), named))
            {
                // Both named after their robot: say so (the fix is Config::module).
                return Err(if !named && !first_named {
                    Error::DuplicateRobot {
                        robot: out.module,
                        first,
                        second: spec.name,
                    }
                } else {
                    Error::DuplicateModule {
                        module: out.module,
                        first,
                        second: spec.name,
                    }
                });
            }
            index.push((
                out.module.clone(),
                spec.name.clone(),
                options.frames.as_ref().map(Vec::len),
            ));
            outputs.push(out);
        }
        let mut written = Vec::new();
        for out in &outputs {
            let path = dir.join(file_name(&out.module));
            write_if_changed(&path, &out.code)?;
            written.push(path);
        }
        write_if_changed(&dir.join(file_name(INDEX_STEM)), &index_source(&index))?;
        Ok(written)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cross_check_is_on_by_default_and_in_default() {
        assert_eq!(Config::new().cross_check_setting(), Some(1e-9));
        assert_eq!(Config::default().cross_check_setting(), Some(1e-9));
        assert_eq!(Config::new().cross_check(false).cross_check_setting(), None);
        let mut c = Config::new();
        c.cross_check_tolerance(1e-6);
        assert_eq!(c.cross_check_setting(), Some(1e-6));
    }

    #[test]
    fn per_spec_settings_apply_to_the_spec_added_last() {
        let mut c = Config::new();
        c.spec("a.toml").spec("b.toml").frames(["tip"]).module("b2");
        assert_eq!(c.specs[0].1, SpecOptions::new());
        assert_eq!(
            c.specs[1].1,
            SpecOptions::new().frames(["tip"]).module("b2")
        );
        let e = Config::new()
            .module("x")
            .spec("a.toml")
            .compile()
            .unwrap_err();
        assert!(matches!(e, Error::NoSpec { setting: "module" }), "{e}");
    }
}

//! The `build.rs` interface, shaped like prost-build: a small [`Config`] builder, a one-line
//! [`compile_specs`], and the I/O-free [`generate_to_string`] for tests.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::emit::{self, EmitError};
use crate::error::SpecError;
use crate::model::Model;
use crate::sha256;

/// Why generation failed. Its `Debug` form is its message, so a `build.rs` returning
/// `Result<(), Error>` fails the build with the spec's `file:line:column: field: problem`.
#[derive(Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The spec is invalid.
    #[error(transparent)]
    Spec(Box<SpecError>),
    /// The spec is valid but cannot be emitted as Rust.
    #[error("{file}: cannot generate code: {source}")]
    Emit {
        /// Spec file.
        file: String,
        /// Why.
        source: Box<EmitError>,
    },
    /// Reading a spec or writing the output failed.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// The OS error.
        message: String,
    },
    /// The generated tokens did not parse (a generator bug).
    #[error("internal error: generated code for {file} does not parse: {message}")]
    Internal {
        /// Spec file.
        file: String,
        /// Parser message.
        message: String,
    },
    /// Two specs of one `compile` name the same robot, so both would write `<robot>.rs`.
    #[error("{first} and {second} both define robot {robot:?} (both would write {robot}.rs)")]
    DuplicateRobot {
        /// The robot name.
        robot: String,
        /// First spec.
        first: String,
        /// Second spec.
        second: String,
    },
    /// Two specs of one `compile` were given the same module name (see [`Config::module`]),
    /// so both would write `<module>.rs`.
    #[error("{first} and {second} both generate module {module:?} (both would write {module}.rs)")]
    DuplicateModule {
        /// The module name.
        module: String,
        /// First spec.
        first: String,
        /// Second spec.
        second: String,
    },
    /// A module name given to [`Config::module`] is not usable.
    #[error("{file}: module name {module:?}: {problem}")]
    BadModule {
        /// Spec file.
        file: String,
        /// The name given.
        module: String,
        /// Why.
        problem: String,
    },
    /// A frame given to [`Config::frames`] is not a frame of the spec.
    #[error("{file}: Config::frames: no frame {frame:?} in this spec (its frames: {known})")]
    UnknownFrame {
        /// Spec file.
        file: String,
        /// The frame asked for.
        frame: String,
        /// The spec's frames, comma-separated.
        known: String,
    },
    /// A frame selection that cannot be generated (empty, a frame twice, without the default
    /// frame, or without a frame a `[dynamics]` body hangs on).
    #[error("{file}: Config::frames: {problem}")]
    FrameSelection {
        /// Spec file.
        file: String,
        /// Why.
        problem: String,
    },
    /// The build-time cross-check ([`Config::cross_check`]) found the spec's screw model and
    /// its DH table describing different robots.
    #[error(
        "{file}: frame `{frame}`: the PoE model (screws, home pose) and the DH rows disagree by \
         {position:.3e} m and {rotation:.3e} rad (tolerance {tolerance:e} m, {tolerance:e} rad) at q = {q:?}; \
         fix the spec (`poekin check {file}` compares every frame) or turn the check off with \
         Config::cross_check(false)"
    )]
    ModelsDisagree {
        /// Spec file.
        file: String,
        /// The frame (with a DH row of the same name).
        frame: String,
        /// Largest position disagreement over the sampled configurations (m).
        position: f64,
        /// Largest rotation disagreement (rad).
        rotation: f64,
        /// The tolerance, in m and in rad.
        tolerance: f64,
        /// The configuration of the worst disagreement (rad or m per joint).
        q: Vec<f64>,
    },
    /// A per-spec setting ([`Config::frames`], [`Config::module`]) was given before any
    /// [`Config::spec`], so it applies to no spec.
    #[error(
        "Config::{setting} was called before any Config::spec: it applies to the spec added last"
    )]
    NoSpec {
        /// `frames` or `module`.
        setting: &'static str,
    },
    /// `OUT_DIR` is unset and no output directory was configured.
    #[error("OUT_DIR is not set: call Config::compile from a build script or set Config::out_dir")]
    NoOutDir,
}

impl From<SpecError> for Error {
    fn from(e: SpecError) -> Error {
        Error::Spec(Box::new(e))
    }
}

impl fmt::Debug for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(self, f)
    }
}

/// A spec's text and the name it is reported and recorded under (e.g. `psm-spec/psm.toml`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecSource {
    /// Name used in messages and in the generated header (`/`-separated).
    pub name: String,
    /// TOML text.
    pub text: String,
}

impl SpecSource {
    /// A spec from memory.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SpecSource {
        SpecSource {
            name: name.into().replace('\\', "/"),
            text: text.into(),
        }
    }

    /// Reads a spec file; its name is the path as given. The read is bounded (a device such
    /// as `/dev/zero` or a directory is an error, not a hang) and non-UTF-8 text is reported
    /// at its line and column, as for the CLI.
    pub fn read(path: impl AsRef<Path>) -> Result<SpecSource, Error> {
        let path = path.as_ref();
        let text = crate::validate::read_spec(path)?;
        Ok(SpecSource::new(path.display().to_string(), text))
    }

    /// SHA-256 of the text, lower-case hex.
    pub fn sha256(&self) -> String {
        sha256::hex(self.text.as_bytes())
    }
}

/// Validates a spec and returns the generated, formatted Rust source (with the default
/// [`Config`], so the code needs the crate `poekin-math`). No I/O.
pub fn generate_to_string(spec: &SpecSource) -> Result<String, Error> {
    Config::new().generate_to_string(spec)
}

/// Per-spec settings: which frames get code and the name of the module. Given to
/// [`Config::spec_with`] or [`Config::generate_to_string_with`]; [`Config::frames`] and
/// [`Config::module`] set them on the spec added last.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct SpecOptions {
    frames: Option<Vec<String>>,
    module: Option<String>,
    kinematics_only: bool,
}

impl SpecOptions {
    /// Every frame, the module named after the robot (what [`Config::spec`] uses).
    pub fn new() -> SpecOptions {
        SpecOptions::default()
    }

    /// Only these frames get functions (see [`Config::frames`]).
    pub fn frames<S: Into<String>>(mut self, frames: impl IntoIterator<Item = S>) -> SpecOptions {
        self.frames = Some(frames.into_iter().map(Into::into).collect());
        self
    }

    /// The module (and output file stem) name (see [`Config::module`]).
    pub fn module(mut self, module: impl Into<String>) -> SpecOptions {
        self.module = Some(module.into());
        self
    }

    /// Kinematics only, even for a spec with `[dynamics]` (see [`Config::kinematics_only`]).
    pub fn kinematics_only(mut self) -> SpecOptions {
        self.kinematics_only = true;
        self
    }
}

/// One generated module.
struct Output {
    code: String,
    module: String,
}

/// Why `module` cannot name a generated module (and its `<module>.rs`), if it cannot.
fn module_problem(module: &str) -> Option<String> {
    if let Some(k) = crate::validate::name_problem(module) {
        return Some(k.to_string());
    }
    if crate::validate::robot_name_problem(module).is_some() || module == "_" {
        return Some("a Rust keyword cannot name a module".into());
    }
    if module.chars().any(|c| c.is_ascii_uppercase()) {
        return Some("module names are lower case (rustc's non_snake_case lint)".into());
    }
    if module == INDEX_STEM {
        return Some(format!(
            "{INDEX_STEM}.rs is the index of the generated modules"
        ));
    }
    None
}

/// The file (`<INDEX_STEM>.rs` in the output directory) that declares every generated module.
const INDEX_STEM: &str = "poekin_robots";

/// The generated source and the module name (the output file's stem).
fn generate(
    spec: &SpecSource,
    fast_sin_cos: bool,
    options: &SpecOptions,
    cross_check: Option<f64>,
) -> Result<Output, Error> {
    let model = Model::from_source(&spec.text, &spec.name)?;
    let module = options
        .module
        .clone()
        .unwrap_or_else(|| model.robot.clone());
    if let Some(problem) = module_problem(&module) {
        return Err(Error::BadModule {
            file: spec.name.clone(),
            module,
            problem,
        });
    }
    let mut to_emit = model.clone();
    if options.kinematics_only {
        to_emit.dynamics = None;
    }
    let (emitted, selected) = match &options.frames {
        Some(names) => {
            let (sub, selected) = crate::select::select(&to_emit, names)?;
            (sub, Some(selected))
        }
        None => (to_emit, None),
    };
    if let Some(tolerance) = cross_check {
        let frames: Vec<usize> = selected
            .clone()
            .unwrap_or_else(|| (0..model.frames.len()).collect());
        for d in crate::check::compare(&model, &frames) {
            // `!(x <= tol)`: a NaN disagreement fails.
            if !(d.position <= tolerance && d.rotation <= tolerance) {
                return Err(Error::ModelsDisagree {
                    file: spec.name.clone(),
                    frame: d.frame,
                    position: d.position,
                    rotation: d.rotation,
                    tolerance,
                    q: d.q,
                });
            }
        }
    }
    let sha = spec.sha256();
    let mut generated =
        emit::generate(&emitted, &sha, fast_sin_cos).map_err(|source| Error::Emit {
            file: spec.name.clone(),
            source: Box::new(source),
        })?;
    if let Some(selected) = &selected {
        let n = proc_macro2::Literal::usize_unsuffixed(selected.len());
        let idx = selected
            .iter()
            .map(|&f| proc_macro2::Literal::usize_unsuffixed(f));
        generated.tokens.extend(quote::quote! {
            /// Index in the spec's frame list (the order of all its frames, as the runtime
            /// evaluator numbers them) of each frame of [`FRAMES`]: only these frames were
            /// selected for code generation.
            pub const SPEC_FRAMES: [usize; #n] = [#(#idx),*];
        });
    }
    let file: syn::File = syn::parse2(generated.tokens).map_err(|e| Error::Internal {
        file: spec.name.clone(),
        message: e.to_string(),
    })?;
    let body = prettyplease::unparse(&file);
    let mut out = format!(
        "// @generated by poekin-codegen {} from {} (sha256 {sha}); do not edit\n",
        emit::VERSION,
        comment_text(&spec.name)
    );
    out.push_str("//\n");
    out.push_str(&format!("// Robot `{}`", comment_text(&model.robot)));
    if let Some(d) = &model.description {
        out.push_str(&format!(": {}", comment_text(d)));
    }
    out.push_str(".\n// Units: m, rad. Poses are in the base frame; twists are [omega; v].\n//\n");
    if let Some(selected) = &selected {
        out.push_str(&format!(
            "// Frames selected for code: {} of the spec's {} (SPEC_FRAMES maps them to the spec's frame order).\n//\n",
            selected.len(),
            model.frames.len()
        ));
    }
    if fast_sin_cos {
        out.push_str(
            "// Needs the crates `nalgebra` and `poekin-math` (for its fused sin/cos).\n//\n",
        );
    }
    out.push_str(
        "// Operations per call (adds include subtractions; sincos counts sin_cos calls):\n",
    );
    let width = generated
        .counts
        .iter()
        .map(|c| c.name.len())
        .max()
        .unwrap_or(0);
    out.push_str(&format!(
        "//   {:width$}  {:>5} {:>5} {:>5} {:>6}\n",
        "function", "adds", "muls", "negs", "sincos"
    ));
    for c in &generated.counts {
        let k = c.counts;
        out.push_str(&format!(
            "//   {:width$}  {:>5} {:>5} {:>5} {:>6}\n",
            c.name, k.adds, k.muls, k.negs, k.sincos
        ));
    }
    out.push('\n');
    out.push_str(&body);
    Ok(Output { code: out, module })
}

/// Text from a spec (its description, its file name) made safe for one `//` comment line.
///
/// Strings from a spec come from strangers: a line break would end the comment and turn the
/// rest of the text into code compiled into the user's crate, a bare CR is a syntax error, and
/// bidirectional-override characters trip rustc's deny-by-default
/// `text_direction_codepoint_in_comment`. Every character that is not printable as itself
/// (control, line and paragraph separators, format characters such as bidi overrides) is
/// written as its Rust escape (`\n`, `\u{202e}`), so the comment shows what the spec holds and
/// stays one line.
pub(crate) fn comment_text(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        let printable_as_is = matches!(c, '\\' | '"' | '\'') || c.escape_debug().len() == 1;
        if printable_as_is && !is_format_char(c) {
            out.push(c);
        } else if c.escape_debug().len() > 1 {
            out.extend(c.escape_debug());
        } else {
            out.extend(c.escape_unicode());
        }
    }
    out
}

/// Unicode format characters that `escape_debug` may leave alone but that change how a line
/// reads or is lexed: bidi embeddings, overrides and isolates, zero-width and BOM characters.
fn is_format_char(c: char) -> bool {
    matches!(c,
        '\u{00ad}' | '\u{061c}' | '\u{180e}' | '\u{200b}'..='\u{200f}' | '\u{2028}'..='\u{202e}'
        | '\u{2060}'..='\u{2064}' | '\u{2066}'..='\u{206f}' | '\u{feff}' | '\u{fff9}'..='\u{fffb}')
}

/// Output file name of a module: `<module>.rs`.
fn file_name(module: &str) -> String {
    format!("{module}.rs")
}

/// Writes `code` to `path` unless the file already holds exactly that (so Cargo does not
/// rebuild the crate for an unchanged spec).
fn write_if_changed(path: &Path, code: &str) -> Result<(), Error> {
    if std::fs::read_to_string(path).is_ok_and(|old| old == code) {
        return Ok(());
    }
    std::fs::write(path, code).map_err(|e| Error::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

/// The index `poekin_robots.rs`: one `pub mod <module>` per spec, each including its file
/// (relative to the index, so it works in any output directory).
fn index_source(modules: &[(String, String, Option<usize>)]) -> String {
    let mut out = format!(
        "// @generated by poekin-codegen {}; do not edit\n//\n\
         // The robot modules of this build script. Bring them into scope with\n\
         //     include!(concat!(env!(\"OUT_DIR\"), \"/{INDEX_STEM}.rs\"));\n\n",
        emit::VERSION
    );
    for (module, spec, frames) in modules {
        let selected = match frames {
            Some(n) => format!(" ({n} selected frame(s))"),
            None => String::new(),
        };
        out.push_str(&format!(
            "/// Kinematics generated from `{}`{selected}: see `{module}.rs` in `OUT_DIR`.\n\
             pub mod {module} {{\n    include!(\"{module}.rs\");\n}}\n",
            comment_text(spec).replace('`', "'")
        ));
    }
    out
}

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
    /// `None`: [`crate::check::DEFAULT_TOLERANCE`].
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
    /// (default [`crate::check::DEFAULT_TOLERANCE`], 1e-9). A NaN or negative tolerance fails
    /// every comparison.
    pub fn cross_check_tolerance(&mut self, tolerance: f64) -> &mut Config {
        self.tolerance = Some(tolerance);
        self
    }

    fn cross_check_setting(&self) -> Option<f64> {
        (!self.no_cross_check).then(|| self.tolerance.unwrap_or(crate::check::DEFAULT_TOLERANCE))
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

/// `Config::new().spec(..)….compile()` in one call, for a one-line `build.rs`:
///
/// ```no_run
/// // build.rs of a crate with `robot.toml` next to its Cargo.toml
/// fn main() -> Result<(), poekin_codegen::Error> {
///     poekin_codegen::compile_specs(&["robot.toml"]) // writes $OUT_DIR/<robot>.rs
/// }
/// ```
///
/// Outside a build script `OUT_DIR` is unset, and that is an error, not a panic:
///
/// ```
/// # // SAFETY: doctests are single-threaded processes of their own.
/// # unsafe { std::env::remove_var("OUT_DIR") };
/// let e = poekin_codegen::compile_specs(&["robot.toml"]).unwrap_err();
/// assert!(matches!(e, poekin_codegen::Error::NoOutDir));
/// ```
pub fn compile_specs(specs: &[impl AsRef<Path>]) -> Result<(), Error> {
    let mut config = Config::new();
    for s in specs {
        config.spec(s);
    }
    config.compile().map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn module_names_must_be_lower_case_identifiers() {
        assert_eq!(module_problem("psm_si"), None);
        for bad in ["fn", "_", "Psm", "psm-si", "1arm", INDEX_STEM, ""] {
            assert!(module_problem(bad).is_some(), "{bad}");
        }
    }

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

    #[test]
    fn index_declares_every_module_relative_to_itself() {
        let index = index_source(&[
            ("arm".into(), "robots/arm.toml".into(), None),
            ("arm_tip".into(), "robots/arm.toml".into(), Some(1)),
        ]);
        assert!(index.contains("pub mod arm {\n    include!(\"arm.rs\");\n}\n"));
        assert!(index.contains("`robots/arm.toml` (1 selected frame(s))"));
        let file: syn::File = syn::parse_str(&index).unwrap();
        assert_eq!(file.items.len(), 2);
    }
}

//! `Config::fast_sin_cos`: on by default (calls `poekin_math::SinCos`, bound on `T`), and off
//! gives code that needs only nalgebra.

use poekin_codegen::{Config, SpecSource, generate_to_string};

fn spec() -> SpecSource {
    SpecSource::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/psm-spec/psm-classic.toml"
    ))
    .unwrap()
}

#[test]
fn default_calls_poekin_math() {
    let code = generate_to_string(&spec()).unwrap();
    assert_eq!(code, Config::new().generate_to_string(&spec()).unwrap());
    assert_eq!(code, Config::default().generate_to_string(&spec()).unwrap());
    assert!(code.contains("::poekin_math::SinCos::sin_cos_fast(q_yaw)"));
    assert!(code.contains("T: ::nalgebra::SimdRealField + Copy + ::poekin_math::SinCos"));
    assert!(!code.contains("simd_sin"));
}

#[test]
fn off_needs_only_nalgebra() {
    let code = Config::new()
        .fast_sin_cos(false)
        .generate_to_string(&spec())
        .unwrap();
    assert!(!code.contains("poekin_math"), "{code}");
    assert!(code.contains("::nalgebra::SimdComplexField::simd_sin_cos(q_yaw)"));
    // The same functions with the same operation counts (the header table).
    let fast = generate_to_string(&spec()).unwrap();
    let counts = |c: &str| -> Vec<String> {
        c.lines()
            .filter(|l| l.starts_with("//   "))
            .map(String::from)
            .collect()
    };
    assert!(counts(&code).len() > 20);
    assert_eq!(counts(&code), counts(&fast));
}

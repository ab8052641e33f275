//! Prints the dVRK `measured_cp` (tool tip pose in the PSM base frame) and the body Jacobian for
//! a joint vector, from the compiled-in generated code, and checks it against the runtime
//! evaluator and the DH table.
//!
//! `cargo run --release --example measured_cp -- 0.3 -0.2 0.12 0.7 0.4 0.5`
//! (yaw, pitch, insertion [m], roll, wrist_pitch, wrist_yaw; rad unless noted)

use poekin::generated::psm_classic as g;
use poekin::{Engine, Robot};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse())
        .collect::<Result<_, _>>()?;
    let q: [f64; g::N] = match args.len() {
        0 => [0.3, -0.2, 0.12, 0.7, 0.4, 0.5],
        _ => args
            .as_slice()
            .try_into()
            .map_err(|_| format!("give {} joint values: {:?}", g::N, g::JOINT_NAMES))?,
    };
    let robot = Robot::from_file(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/psm-spec/psm-classic.toml"
    ))?;
    let tip = robot.frame(Some("tool_tip"))?;
    let t = g::fk_tool_tip(&q);
    let jb = g::jacobian_body_tool_tip(&q);
    println!("q = {q:?}");
    println!("measured_cp (base frame, m):{t}");
    println!("body Jacobian [omega; v] in the tool_tip frame:{jb}");
    let runtime = (robot.fk(tip, &q)? - t).abs().max();
    let dh = (robot.fk_with(Engine::Dh, tip, &q)? - t).abs().max();
    println!("max |generated - runtime| = {runtime:.1e}, max |generated - DH| = {dh:.1e}");
    Ok(())
}

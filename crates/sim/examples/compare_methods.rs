//! Every control law of the registry on one scenario, from the library: load a scenario, run a
//! session per method, print how each ended: `cargo run -p trifocal-sim --example
//! compare_methods [SCENARIO]` (a file or a built-in name; `pure-translation` by default).

use servo::Method;
use sim::{RunOptions, Scenario, Session};
use std::path::Path;

fn main() {
    let arg = std::env::args().nth(1).unwrap_or("pure-translation".into());
    let scenario = match Scenario::from_path_or_builtin(Path::new(&arg)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(2);
        }
    };
    let opts = RunOptions::from_scenario(&scenario);
    println!(
        "{}: {} points, {} iterations at most",
        scenario.name,
        scenario.points.len(),
        scenario.servo.max_iterations
    );
    for &method in Method::ALL {
        let session = Session::new(&scenario, opts);
        let mut controller = match session.build_controller(method) {
            Ok(c) => c,
            Err(e) => {
                println!("  {:12} cannot be set up: {e}", method.name());
                continue;
            }
        };
        let s = session.run(controller.as_mut()).summary;
        println!(
            "  {:12} {:9} after {:4} iterations: {:.2e} m, {:.2e} deg from the goal, path {:.3} m",
            method.name(),
            if s.converged { "converged" } else { "stopped" },
            s.iterations,
            s.final_translation_error_m,
            s.final_rotation_error_deg,
            s.path_length_m
        );
    }
}

//! The figures and the HTML report of one run: `cargo run -p trifocal-servo --example
//! run_report [DIR]` runs the trifocal law on the built-in general-motion case and writes the
//! paper's figures (camera path, image trajectories, control inputs, errors; SVG and PNG) and a
//! self-contained `report.html` into DIR (`out/run-report` by default).

use servo::Method;
use sim::{RunOptions, Scenario, Session};
use std::path::PathBuf;

fn main() {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or("out/run-report".into()));
    let scenario = Scenario::builtin("general-motion").expect("built-in scenario");
    let session = Session::new(&scenario, RunOptions::from_scenario(&scenario));
    let mut law = session
        .build_controller(Method::Trifocal)
        .expect("controller");
    let result = session.run(law.as_mut());
    match report::write_run_report(&dir, &scenario.setup(), &result) {
        Ok(page) => println!("wrote {} and its figures", page.display()),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}

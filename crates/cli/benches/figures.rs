//! How long the figures of one run take to render (SVG and PNG of all four), on the built-in
//! general-motion case (943 iterations, 9 points), and the two comparison figures.

use criterion::{criterion_group, criterion_main, Criterion};
use servo::Method;
use sim::{RunOptions, Scenario, Session};

fn figures(c: &mut Criterion) {
    let scenario = Scenario::builtin("general-motion").expect("built-in");
    let opts = RunOptions::from_scenario(&scenario);
    let session = Session::new(&scenario, opts);
    let mut controller = session.build_controller(Method::Trifocal).expect("law");
    let result = session.run(controller.as_mut());
    let setup = scenario.setup();
    c.bench_function("run_figures general-motion (4 figures, SVG + PNG)", |b| {
        b.iter(|| report::run_figures(&setup, &result).expect("figures"))
    });
    c.bench_function("comparison_figures general-motion (1 run)", |b| {
        b.iter(|| report::comparison_figures(&setup, &[(0, &result)]).expect("figures"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = figures
}
criterion_main!(benches);

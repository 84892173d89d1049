// The CLI author wires `plot::render_run` into `rvdock run`; until then the module is only
// exercised by its tests, so its items would be reported as dead code.
#[allow(dead_code)]
mod plot;

fn main() {}

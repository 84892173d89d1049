//! The embedding API: one agent, driven by a caller's own hand-written plant loop
//! (`examples/embed_agent.rs`), reaches its port within the docking tolerances.

#[path = "../examples/embed_agent.rs"]
mod embed_agent;

#[test]
fn an_agent_in_a_foreign_plant_loop_reaches_its_port() {
    let sc = rvdock::scenario::Scenario::paper();
    let (dr, dv) = embed_agent::fly(35.0);
    assert!(dr < sc.success.position_tol_m, "position error {dr} m");
    assert!(dv < sc.success.velocity_tol_mps, "velocity error {dv} m/s");
    // Not trivially there: the servicer starts 23 m away.
    let (dr0, _) = embed_agent::fly(0.0);
    assert!(dr0 > 20.0, "{dr0}");
}

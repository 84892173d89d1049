//! Set-ups shared by the MPC tests.

use rvdock::control::inner::tracking_error;
use rvdock::control::{Mpc, MpcInput, MpcSetup, NeighbourState, OwnState};
use rvdock::plant::{exact_own_state, exact_target_view, Truth};
use rvdock::scenario::Scenario;

/// Servicer 1's MPC of the paper scenario with one neighbour slot, its set-up changed by
/// `configure`, after one step from its initial state with the neighbour `neighbour(own)` in
/// that slot and `r_hold = 3 m`.
pub fn paper_first_step(
    configure: impl FnOnce(&mut MpcSetup),
    neighbour: impl FnOnce(&OwnState) -> NeighbourState,
) -> (Scenario, Mpc) {
    let sc = Scenario::paper();
    let truth = Truth::new(&sc);
    let mut setup = sc.agent_config(0).unwrap().mpc;
    setup.neighbours = 1;
    configure(&mut setup);
    let mut mpc = Mpc::new(setup).unwrap();
    let own = exact_own_state(&truth, 0);
    let view = exact_target_view(&truth);
    let port = sc.servicers[0].docking_port_m;
    let x0 = tracking_error(&own, &view, &view.docking_reference(&port));
    let nb = neighbour(&own);
    mpc.step(&MpcInput {
        x0: &x0,
        own: &own,
        view: &view,
        port_m: &port,
        neighbours: &[Some(nb)],
        holding_radius_m: 3.0,
        nav: Default::default(),
    });
    (sc, mpc)
}

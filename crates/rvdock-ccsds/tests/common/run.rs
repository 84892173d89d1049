//! A simulated run as the exporter's input, with the target's ECI states rebuilt by
//! propagating [`TargetOrbit`] (the simulator does not record them).

use rvdock::dynamics::{step_translation, TargetOrbit, TranslationModel};
use rvdock::math::so3;
use rvdock::scenario::{Scenario, TruthKind};
use rvdock::sim::RunResult;
use rvdock::time::UtcEpoch;
use rvdock_ccsds::{RunEphemeris, ServicerSample, TargetSample};

/// The run's states as the exporter's typed input.
pub fn ephemeris(sc: &Scenario, run: &RunResult, epoch: UtcEpoch) -> RunEphemeris {
    let model = match sc.sim.truth {
        TruthKind::Nonlinear => TranslationModel::Nonlinear { j2: sc.j2 },
        TruthKind::Cw => TranslationModel::Cw,
    };
    let mut orbit = TargetOrbit::new(&sc.orbit, model);
    let target = run
        .target
        .iter()
        .enumerate()
        .map(|(k, t)| {
            if k > 0 {
                for _ in 0..sc.sim.substeps {
                    step_translation(&mut orbit, &mut [], &[], sc.sim.integrator_dt_s);
                }
            }
            let (r, v) = orbit.eci_state();
            TargetSample {
                t_s: t.t_s,
                position_eci_m: r,
                velocity_eci_mps: v,
                q_body_to_eci: t.quaternion,
                q_eci_to_lvlh: t.r_oi,
            }
        })
        .collect();
    let n = sc.servicers.len();
    let mut servicers = vec![Vec::with_capacity(run.target.len()); n];
    for s in &run.samples {
        servicers[s.id - 1].push(ServicerSample {
            position_lvlh_m: s.position_m,
            velocity_lvlh_mps: s.velocity_mps,
            q_body_to_eci: nalgebra::UnitQuaternion::from_rotation_matrix(&so3::exp(
                &s.rotation_vector_rad,
            )),
        });
    }
    RunEphemeris {
        epoch,
        j2: matches!(model, TranslationModel::Nonlinear { j2: true }),
        target,
        servicers,
    }
}

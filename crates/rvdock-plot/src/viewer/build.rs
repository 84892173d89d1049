//! [`ViewerData`] from a run: decimation, attitudes in LVLH, the event list.

use nalgebra::{UnitQuaternion, Vector3};

use super::{
    Corridor, KeepOut, ObstacleShape, ServicerTrack, TargetTrack, ViewerData, ViewerError,
    ViewerEvent, ViewerOptions, FORMAT,
};
use crate::rundir::RunView;

/// The smallest stride `k` such that every k-th of `n` samples, plus the last, fits `max`.
pub(crate) fn stride(n: usize, bodies: usize, max_body_samples: usize) -> usize {
    let max_frames = (max_body_samples / bodies.max(1)).max(2);
    if n <= max_frames {
        return 1;
    }
    // ⌈(n − 1) / k⌉ + 1 ≤ max_frames  ⇔  k ≥ (n − 1) / (max_frames − 1).
    (n - 1).div_ceil(max_frames - 1)
}

/// The kept sample indices: `0, k, 2k, …` and the last.
pub(crate) fn kept(n: usize, k: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(k.max(1)).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

fn wxyz(q: &UnitQuaternion<f64>) -> [f64; 4] {
    let q = q.quaternion();
    [q.w, q.i, q.j, q.k]
}

/// `q` or `−q`, whichever is nearer `prev` (the same rotation; keeps the series continuous).
fn continuous(q: UnitQuaternion<f64>, prev: Option<&[f64; 4]>) -> [f64; 4] {
    let a = wxyz(&q);
    match prev {
        Some(p) if a.iter().zip(p).map(|(x, y)| x * y).sum::<f64>() < 0.0 => a.map(|x| -x),
        _ => a,
    }
}

fn norm(v: &[f64; 3]) -> f64 {
    Vector3::from(*v).norm()
}

/// A label table: each distinct string once, in order of first use.
#[derive(Default)]
struct Labels(Vec<String>);

impl Labels {
    fn index(&mut self, s: &str) -> Result<u16, ViewerError> {
        if let Some(k) = self.0.iter().position(|l| l == s) {
            return Ok(k as u16);
        }
        if self.0.len() >= u16::MAX as usize {
            return Err(ViewerError::Invalid {
                field: "labels".into(),
                reason: "more than 65535 distinct status strings".into(),
            });
        }
        self.0.push(s.to_owned());
        Ok((self.0.len() - 1) as u16)
    }
}

pub(super) fn build(run: &RunView, opts: &ViewerOptions) -> Result<ViewerData, ViewerError> {
    let sc = &run.scenario;
    let rec = &run.recording;
    let sum = &run.summary;
    let n = rec.t_s.len();
    let ns = rec.servicers.len();
    if ns != sc.servicers.len() {
        return Err(ViewerError::Invalid {
            field: "servicers".into(),
            reason: format!("{ns} recorded, the scenario has {}", sc.servicers.len()),
        });
    }
    let k = stride(n, ns + 1, opts.max_body_samples);
    let idx = kept(n, k);
    let r_oi = |j: usize| rec.r_oi[j];

    let mut target_q: Vec<[f64; 4]> = Vec::with_capacity(idx.len());
    for &j in &idx {
        let q = continuous(r_oi(j) * rec.target_attitude[j], target_q.last());
        target_q.push(q);
    }

    let c = &sc.controller;
    // The paper gives no dimensions: a target box inside the smallest holding sphere, and
    // servicers small enough that a docked one (its centre at the port) clears the box.
    let half_target = 0.5 * c.holding_radius_min_m;
    let mut labels = Labels::default();
    let mut servicers = Vec::with_capacity(ns);
    for (i, s) in rec.servicers.iter().enumerate() {
        let cfg = &sc.servicers[i];
        let port = [
            cfg.docking_port_m.x,
            cfg.docking_port_m.y,
            cfg.docking_port_m.z,
        ];
        // Docked, a servicer's attitude is the target's: its box faces the target's face.
        let gap = norm(&port) - half_target;
        let half = (0.2 * c.holding_radius_min_m)
            .min(0.5 * gap)
            .max(0.05 * c.holding_radius_min_m);
        let mut att: Vec<[f64; 4]> = Vec::with_capacity(idx.len());
        for &j in &idx {
            let r_i = UnitQuaternion::from_scaled_axis(Vector3::from(s.rotation_vector_rad[j]));
            let q = continuous(r_oi(j) * r_i, att.last());
            att.push(q);
        }
        let figures = sum.servicers.iter().find(|f| f.id == s.id);
        let pick = |v: &Vec<f64>| idx.iter().map(|&j| v[j]).collect::<Vec<f64>>();
        let norms = |v: &Vec<[f64; 3]>| idx.iter().map(|&j| norm(&v[j])).collect::<Vec<f64>>();
        let mut lab = |v: &Vec<String>| -> Result<Vec<u16>, ViewerError> {
            idx.iter().map(|&j| labels.index(&v[j])).collect()
        };
        servicers.push(ServicerTrack {
            id: s.id,
            docking_port_m: port,
            half_extents_m: [half; 3],
            corridor: sc.corridor.map(|c| {
                Corridor::of(&rvdock::control::Corridor::new(cfg.docking_port_m, None, c))
            }),
            docked: figures.is_some_and(|f| f.docked),
            t_dock_s: figures.and_then(|f| f.t_dock_s()),
            position_m: idx.iter().map(|&j| s.position_m[j]).collect(),
            attitude_lvlh: att,
            speed_mps: norms(&s.velocity_mps),
            angular_rate_radps: norms(&s.angular_velocity_radps),
            force_n: norms(&s.force_n),
            torque_nm: norms(&s.torque_nm),
            port_distance_m: pick(&s.pos_err_m),
            holding_radius_m: pick(&s.holding_radius_m),
            mpc_status: lab(&s.mpc_status)?,
            nav_status: lab(&s.nav_status)?,
            fault: lab(&s.fault)?,
        });
    }

    let mut events = Vec::new();
    for p in &sum.servicer_pairs {
        events.push(ViewerEvent {
            t_s: p.t_s,
            kind: "closest_approach".into(),
            label: format!(
                "closest approach S{}–S{}: {:.3} m",
                p.ids[0], p.ids[1], p.min_separation_m
            ),
            servicers: p.ids.to_vec(),
            detail: format!(
                "servicers {} and {} at their smallest distance, {:.4} m (r_CAS = {} m){}",
                p.ids[0],
                p.ids[1],
                p.min_separation_m,
                c.servicer_safety_distance_m,
                if p.violations > 0 {
                    format!("; {} integrator steps closer than r_CAS", p.violations)
                } else {
                    String::new()
                }
            ),
        });
    }
    for s in &servicers {
        if let Some(t) = s.t_dock_s {
            events.push(ViewerEvent {
                t_s: t,
                kind: "docked".into(),
                label: format!("S{} docked", s.id),
                servicers: vec![s.id],
                detail: format!(
                    "servicer {}: from {t:.1} s on, all four errors stay within the docking tolerances",
                    s.id
                ),
            });
        }
    }
    let faults = &sum.faults;
    let listed = faults.events.len().min(opts.max_fault_events);
    for e in &faults.events[..listed] {
        events.push(ViewerEvent {
            t_s: e.t_s,
            kind: "fault".into(),
            label: if e.servicer == 0 {
                e.kind.clone()
            } else {
                format!("{} S{}", e.kind, e.servicer)
            },
            servicers: if e.servicer == 0 {
                Vec::new()
            } else {
                vec![e.servicer]
            },
            detail: e.detail.clone(),
        });
    }
    events.sort_by(|a, b| a.t_s.total_cmp(&b.t_s));

    Ok(ViewerData {
        format: FORMAT.into(),
        scenario: sum.scenario.clone(),
        truth: sum.truth.clone(),
        docked_all: sum.docked_all,
        source_samples: n,
        stride: k,
        t_s: idx.iter().map(|&j| rec.t_s[j]).collect(),
        target: TargetTrack {
            half_extents_m: [half_target; 3],
            attitude_lvlh: target_q,
        },
        servicers,
        obstacles: sc
            .obstacles
            .iter()
            .map(|o| ObstacleShape {
                center_m: [o.center_m.x, o.center_m.y, o.center_m.z],
                radius_m: o.radius_m,
            })
            .collect(),
        keep_out: KeepOut {
            servicer_safety_distance_m: c.servicer_safety_distance_m,
            holding_radius_initial_m: c.holding_radius_initial_m,
            holding_radius_min_m: c.holding_radius_min_m,
        },
        labels: labels.0,
        events,
        events_dropped: faults.events_dropped + (faults.events.len() - listed) as u64,
    })
}

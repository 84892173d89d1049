use std::path::PathBuf;

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rvdock::scenario::Scenario;

use super::build::{kept, stride};
use super::*;

/// The paper scenario, cut to `duration_s`.
pub(crate) fn short_paper(duration_s: f64) -> Scenario {
    let mut file = Scenario::paper().file;
    file.sim.duration_s = duration_s;
    Scenario::from_parsed(file, std::path::Path::new("<short paper>")).unwrap()
}

/// A fresh empty directory under the target directory.
pub(crate) fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rvdock-plot-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn quat(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]))
}

#[test]
fn stride_is_the_smallest_that_fits() {
    for n in [1, 2, 3, 10, 401, 1000, 4001, 100_001] {
        for bodies in [1, 2, 4, 11] {
            for max in [2, 7, 40, 1000, 40_000] {
                let k = stride(n, bodies, max);
                let v = kept(n, k);
                let max_frames = (max / bodies).max(2);
                assert!(
                    v.len() <= max_frames.max(1),
                    "n {n} bodies {bodies} max {max}: {} frames",
                    v.len()
                );
                assert_eq!(v[0], 0);
                assert_eq!(*v.last().unwrap(), n - 1);
                assert!(v.windows(2).all(|w| w[1] > w[0] && w[1] - w[0] <= k));
                if k > 1 {
                    assert!(
                        kept(n, k - 1).len() > max_frames,
                        "stride {k} is not the smallest"
                    );
                }
            }
        }
    }
}

/// The frames as the core computes them: `r_d = R_OT p` with `R_OT = R_OI R_d` (matrices), and
/// `‖r − r_d‖` recorded per sample. The viewer's target quaternion must put the port there.
#[test]
fn target_attitude_in_lvlh_carries_the_port_to_the_docking_reference() {
    let sc = short_paper(3.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let d = ViewerData::from_run(&sc, &run, &ViewerOptions::default()).unwrap();
    assert_eq!(d.t_s.len(), run.target.len());
    for s in &d.servicers {
        let port = Vector3::from(s.docking_port_m);
        for k in 0..d.t_s.len() {
            let r_d = quat(&d.target.attitude_lvlh[k]) * port;
            let r = Vector3::from(s.position_m[k]);
            let dist = (r - r_d).norm();
            assert!(
                (dist - s.port_distance_m[k]).abs() <= 1e-9 * (1.0 + dist),
                "servicer {} at t = {}: ‖r − R_OT p‖ = {dist}, recorded {}",
                s.id,
                d.t_s[k],
                s.port_distance_m[k]
            );
        }
    }
    // Attitude error ‖log(R R_dᵀ)‖ is the angle between the body and the target attitudes,
    // the same in LVLH as in ECI.
    for sample in &run.samples {
        let s = &d.servicers[sample.id - 1];
        let k = d.t_s.iter().position(|t| *t == sample.t_s).unwrap();
        let angle = quat(&s.attitude_lvlh[k]).angle_to(&quat(&d.target.attitude_lvlh[k]));
        assert!(
            (angle - sample.att_err_rad).abs() < 1e-7,
            "servicer {} at {}: {angle} vs {}",
            sample.id,
            sample.t_s,
            sample.att_err_rad
        );
    }
}

#[test]
fn a_run_directory_gives_the_data_of_the_run_in_memory() {
    let sc = short_paper(2.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let dir = temp_dir("from-dir");
    rvdock::sim::write_run(&dir, &sc, &run).unwrap();
    let opts = ViewerOptions::default();
    let a = ViewerData::from_run(&sc, &run, &opts).unwrap();
    let b = ViewerData::from_dir(&dir, &opts).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(a.t_s.len(), b.t_s.len());
    assert_eq!(a.labels, b.labels);
    assert_eq!(a.events, b.events);
    assert_eq!(a.keep_out, b.keep_out);
    assert_eq!(a.obstacles, b.obstacles);
    // The CSV files hold 10 significant digits.
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-8 * (1.0 + x.abs());
    for k in 0..a.t_s.len() {
        assert!(close(a.t_s[k], b.t_s[k]));
        assert!(
            quat(&a.target.attitude_lvlh[k]).angle_to(&quat(&b.target.attitude_lvlh[k])) < 1e-8
        );
    }
    for (s, t) in a.servicers.iter().zip(&b.servicers) {
        assert_eq!((s.id, s.docked, s.t_dock_s), (t.id, t.docked, t.t_dock_s));
        assert_eq!(s.mpc_status, t.mpc_status);
        for k in 0..a.t_s.len() {
            for c in 0..3 {
                assert!(close(s.position_m[k][c], t.position_m[k][c]));
            }
            assert!(quat(&s.attitude_lvlh[k]).angle_to(&quat(&t.attitude_lvlh[k])) < 1e-8);
            assert!(close(s.speed_mps[k], t.speed_mps[k]));
            assert!(close(s.force_n[k], t.force_n[k]));
            assert!(close(s.port_distance_m[k], t.port_distance_m[k]));
        }
    }
}

#[test]
fn decimation_keeps_the_ends_and_the_budget() {
    let sc = short_paper(4.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let opts = ViewerOptions {
        max_body_samples: 40,
        ..Default::default()
    };
    let d = ViewerData::from_run(&sc, &run, &opts).unwrap();
    assert!(
        d.t_s.len() * (d.servicers.len() + 1) <= 40,
        "{} frames",
        d.t_s.len()
    );
    assert_eq!(d.t_s[0], 0.0);
    assert_eq!(*d.t_s.last().unwrap(), run.target.last().unwrap().t_s);
    assert!(d.stride > 1);
    assert_eq!(d.source_samples, run.target.len());
    let last = run.samples.iter().rev().find(|s| s.id == 1).unwrap();
    assert_eq!(
        *d.servicers[0].position_m.last().unwrap(),
        [last.position_m.x, last.position_m.y, last.position_m.z]
    );
}

#[test]
fn events_list_closest_approaches_dockings_and_faults() {
    let sc = short_paper(2.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let d = ViewerData::from_run(&sc, &run, &ViewerOptions::default()).unwrap();
    let approaches: Vec<&ViewerEvent> = d
        .events
        .iter()
        .filter(|e| e.kind == "closest_approach")
        .collect();
    assert_eq!(approaches.len(), run.summary.servicer_pairs.len());
    for p in &run.summary.servicer_pairs {
        let e = approaches
            .iter()
            .find(|e| e.servicers == p.ids.to_vec())
            .unwrap();
        assert_eq!(e.t_s, p.t_s);
    }
    assert!(d.events.windows(2).all(|w| w[0].t_s <= w[1].t_s));
    // The paper run docks all three: one event each, at the latest of the four convergence
    // times of summary.json.
    let paper = Scenario::paper();
    let full_run = rvdock::sim::run(&paper).unwrap();
    let full = ViewerData::from_run(&paper, &full_run, &ViewerOptions::default()).unwrap();
    for v in &full_run.summary.servicers {
        assert!(v.docked);
        let t = [
            v.t_pos_conv_s,
            v.t_vel_conv_s,
            v.t_att_conv_s,
            v.t_angvel_conv_s,
        ]
        .iter()
        .map(|t| t.unwrap())
        .fold(f64::NEG_INFINITY, f64::max);
        let e: Vec<&ViewerEvent> = full
            .events
            .iter()
            .filter(|e| e.kind == "docked" && e.servicers == vec![v.id])
            .collect();
        assert_eq!(e.len(), 1);
        assert_eq!(e[0].t_s, t);
        assert_eq!(full.servicers[v.id - 1].t_dock_s, Some(t));
    }
}

#[test]
fn fault_events_are_listed_up_to_the_cap_and_counted_beyond() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios/faults/stop-control-10s.toml");
    let mut file = Scenario::from_file(&path).unwrap().file;
    file.sim.duration_s = 12.0;
    let sc = Scenario::from_parsed(file, &path).unwrap();
    let run = rvdock::sim::run(&sc).unwrap();
    let n = run.summary.faults.events.len();
    assert!(n >= 1, "the scenario stops a controller at 10 s");
    let d = ViewerData::from_run(&sc, &run, &ViewerOptions::default()).unwrap();
    assert_eq!(d.events.iter().filter(|e| e.kind == "fault").count(), n);
    let capped = ViewerData::from_run(
        &sc,
        &run,
        &ViewerOptions {
            max_fault_events: 0,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(
        capped.events.iter().filter(|e| e.kind == "fault").count(),
        0
    );
    assert_eq!(
        capped.events_dropped,
        n as u64 + run.summary.faults.events_dropped
    );
}

#[test]
fn validation_names_the_field() {
    let sc = short_paper(1.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let good = ViewerData::from_run(&sc, &run, &ViewerOptions::default()).unwrap();
    let err = |d: &ViewerData| d.validate().unwrap_err().to_string();

    let mut d = good.clone();
    d.servicers[1].speed_mps.pop();
    assert!(err(&d).contains("servicers[1].speed_mps"), "{}", err(&d));

    let mut d = good.clone();
    d.servicers[0].mpc_status[3] = 999;
    assert!(
        err(&d).contains("servicers[0].mpc_status[3]"),
        "{}",
        err(&d)
    );

    let mut d = good.clone();
    d.servicers[2].corridor = Some(Corridor {
        apex_m: [0.0, 0.0, 1.0],
        axis: [0.0, 0.0, 1.0],
        half_angle_rad: 2.0,
        start_distance_m: 3.0,
        pyramid_edges: Vec::new(),
    });
    assert!(
        err(&d).contains("servicers[2].corridor.half_angle_rad"),
        "{}",
        err(&d)
    );

    let mut d = good.clone();
    d.t_s[2] = d.t_s[1];
    assert!(err(&d).contains("t_s[2]"), "{}", err(&d));

    let mut d = good;
    d.obstacles[0].radius_m = -1.0;
    assert!(err(&d).contains("obstacles[0]"), "{}", err(&d));
    assert!(viewer_html(&d).is_err());
}

/// The text of the `<script type="application/json">` element of a page.
pub(crate) fn embedded_json(html: &str) -> serde_json::Value {
    let open = "<script type=\"application/json\" id=\"rvdock-data\">";
    let a = html.find(open).unwrap() + open.len();
    let b = a + html[a..].find("</script>").unwrap();
    serde_json::from_str(&html[a..b]).unwrap()
}

/// With `[corridor]`, every port's corridor is in the data, in the target body frame: the
/// apex `d_a` behind the port on its axis, the mouth `d_a + L` from the apex, and the
/// pyramid's edges on the cone (at `α` from the axis) and on two adjacent faces each.
#[test]
fn the_corridors_come_from_the_scenario() {
    let text = format!(
        "{}\n[corridor]\nhalf_angle_deg = 20.0\nlength_m = 0.6\napex_offset_m = 0.1\nfaces = 6\n",
        rvdock::scenario::PAPER_TOML.replace("duration_s = 40.0", "duration_s = 1.0")
    );
    let sc = Scenario::from_toml_str(&text, std::path::Path::new("corridor.toml")).unwrap();
    let run = rvdock::sim::run(&sc).unwrap();
    let d = ViewerData::from_run(&sc, &run, &ViewerOptions::default()).unwrap();
    d.validate().unwrap();
    for (s, cfg) in d.servicers.iter().zip(&sc.servicers) {
        let c = s.corridor.as_ref().expect("a corridor per port");
        let v = |a: [f64; 3]| nalgebra::Vector3::from(a);
        let (p, n) = (cfg.docking_port_m, v(c.axis));
        assert!(
            (v(c.apex_m) + 0.1 * n - p).norm() < 1e-12,
            "apex {:?}",
            c.apex_m
        );
        assert!((n - p.normalize()).norm() < 1e-12);
        assert!((c.start_distance_m - 0.7).abs() < 1e-12);
        assert!((c.half_angle_rad - 20f64.to_radians()).abs() < 1e-12);
        let ctl = rvdock::control::Corridor::new(p, None, sc.corridor.unwrap());
        assert_eq!(c.pyramid_edges.len(), 6);
        for (k, e) in c.pyramid_edges.iter().enumerate() {
            let e = v(*e);
            assert!(
                (e.dot(&n).acos() - c.half_angle_rad).abs() < 1e-9,
                "edge {k}"
            );
            let on = ctl
                .face_normals
                .iter()
                .filter(|f| f.dot(&e).abs() < 1e-9)
                .count();
            assert_eq!(on, 2, "edge {k} lies on {on} faces");
        }
    }
    // Without the section, none.
    let d = ViewerData::from_run(
        &short_paper(1.0),
        &rvdock::sim::run(&short_paper(1.0)).unwrap(),
        &ViewerOptions::default(),
    )
    .unwrap();
    assert!(d.servicers.iter().all(|s| s.corridor.is_none()));
}

#[test]
fn the_page_embeds_everything_and_the_data_round_trip() {
    let sc = short_paper(2.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let mut d = ViewerData::from_run(&sc, &run, &ViewerOptions::default()).unwrap();
    d.scenario = "a </script> <b>name</b>".into();
    d.servicers[0].corridor = Some(Corridor {
        apex_m: [0.0, 0.0, 1.0],
        axis: [0.0, 0.0, 1.0],
        half_angle_rad: 0.3,
        start_distance_m: 4.0,
        pyramid_edges: Vec::new(),
    });
    let html = viewer_html(&d).unwrap();
    assert!(
        !html.contains("{{") && !html.contains("/*{{"),
        "a placeholder is left"
    );
    assert!(
        html.contains("<title>rvdock viewer: a &lt;/script&gt; &lt;b&gt;name&lt;/b&gt;</title>")
    );
    // Exactly the three scripts of the template end a <script> element.
    assert_eq!(html.matches("</script>").count(), 3);
    assert!(html.contains("RVDOCK_THREE"));
    assert!(html.contains("window.rvdockViewer"));
    let v = embedded_json(&html);
    assert_eq!(v["format"], FORMAT);
    assert_eq!(v["scenario"], d.scenario.as_str());
    assert_eq!(v["servicers"][0]["corridor"]["half_angle_rad"], 0.3);
    assert!(v["servicers"][1]["corridor"].is_null());
    let n = d.t_s.len();
    assert_eq!(v["t_s"].as_array().unwrap().len(), n);
    for (i, s) in d.servicers.iter().enumerate() {
        let p = v["servicers"][i]["position_m"].as_array().unwrap();
        assert_eq!(p.len(), n);
        for k in 0..n {
            for c in 0..3 {
                let got = p[k][c].as_f64().unwrap();
                let want = s.position_m[k][c];
                assert!(
                    (got - want).abs() <= 5e-7 * want.abs().max(1e-30),
                    "{got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn the_embedded_scripts_cannot_end_their_element() {
    for (name, text) in [
        ("three bundle", THREE),
        ("viewer.js", SCRIPT),
        ("three licence", THREE_LICENSE),
    ] {
        let lower = text.to_ascii_lowercase();
        assert!(!lower.contains("</script"), "{name} contains </script");
        assert!(!lower.contains("<!--"), "{name} contains <!--");
    }
    assert!(!THREE_LICENSE.contains("*/"));
    assert!(
        THREE_LICENSE.contains("MIT License")
            || THREE_LICENSE.contains("Permission is hereby granted")
    );
}

#[test]
fn write_viewer_writes_the_page_atomically() {
    let sc = short_paper(1.0);
    let run = rvdock::sim::run(&sc).unwrap();
    let d = ViewerData::from_run(&sc, &run, &ViewerOptions::default()).unwrap();
    let dir = temp_dir("write");
    let path = write_viewer(&dir, &d).unwrap();
    assert_eq!(path, dir.join("viewer.html"));
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, vec!["viewer.html".to_owned()]);
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        viewer_html(&d).unwrap()
    );
    let missing = write_viewer(&dir.join("no/such/dir"), &d)
        .unwrap_err()
        .to_string();
    assert!(missing.contains("viewer.html"), "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

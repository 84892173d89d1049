//! The messages' structure, their round trip through the crate's own reader, the AEM
//! quaternion convention against the standard's worked example, and the input errors.

use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use rvdock::math::{KeplerElements, LvlhFrame, MU_EARTH_M3PS2};
use rvdock::time::UtcEpoch;
use rvdock_ccsds::export::{relative_oem, servicer_eci_states, target_aem};
use rvdock_ccsds::{
    export, Aem, ExportError, ExportOptions, Oem, RunEphemeris, ServicerSample, TargetSample,
};

/// A target on a Kepler orbit sampled every `dt_s` (two-body closed form is not needed here:
/// only a consistent `(r, v, R_OI)` per sample), servicers with given LVLH states.
fn run(
    epoch: &str,
    n: usize,
    dt_s: f64,
    servicers: &[(Vector3<f64>, Vector3<f64>, Vector3<f64>)],
) -> RunEphemeris {
    let mut target = Vec::new();
    for k in 0..n {
        let el = KeplerElements {
            semi_major_axis_m: 7.0e6,
            eccentricity: 0.01,
            inclination_rad: 0.9,
            raan_rad: 0.4,
            arg_periapsis_rad: 0.3,
            true_anomaly_rad: 0.2 + 1e-3 * k as f64,
        };
        let (r, v) = el.to_eci(MU_EARTH_M3PS2);
        let f = LvlhFrame::from_eci(&r, &v, &Vector3::zeros(), &Vector3::zeros());
        target.push(TargetSample {
            t_s: k as f64 * dt_s,
            position_eci_m: r,
            velocity_eci_mps: v,
            q_body_to_eci: UnitQuaternion::from_scaled_axis(
                Vector3::new(0.3, -0.2, 0.1) * k as f64,
            ),
            q_eci_to_lvlh: UnitQuaternion::from_rotation_matrix(&f.r_oi),
        });
    }
    let servicers = servicers
        .iter()
        .map(|(p, v, w)| {
            (0..n)
                .map(|k| ServicerSample {
                    position_lvlh_m: p + v * (k as f64 * dt_s),
                    velocity_lvlh_mps: *v,
                    q_body_to_eci: UnitQuaternion::from_scaled_axis(w * k as f64),
                })
                .collect()
        })
        .collect();
    RunEphemeris {
        epoch: UtcEpoch::parse(epoch).unwrap(),
        j2: false,
        target,
        servicers,
    }
}

fn opts() -> ExportOptions {
    ExportOptions::new(UtcEpoch::parse("2026-03-01T08:30:00Z").unwrap())
}

fn one_servicer() -> RunEphemeris {
    run(
        "2026-01-01T00:00:00Z",
        50,
        0.1,
        &[(
            Vector3::new(-8.0, 15.0, 16.0),
            Vector3::new(0.01, -0.02, 0.0),
            Vector3::new(0.05, 0.02, -0.4),
        )],
    )
}

/// File names, the version lines, keyword order, line length, ASCII, no `-0`.
#[test]
fn kvn_structure() {
    let msgs = export(&one_servicer(), &opts()).unwrap();
    let names: Vec<&str> = msgs.iter().map(|m| m.file_name.as_str()).collect();
    assert_eq!(
        names,
        [
            "target.oem",
            "target.aem",
            "servicer_1.oem",
            "servicer_1.aem",
            "servicer_1_lvlh.oem"
        ]
    );
    for m in &msgs {
        let first = m.kvn.lines().next().unwrap();
        if m.file_name.ends_with(".oem") {
            assert_eq!(first, "CCSDS_OEM_VERS       = 3.0");
        } else {
            assert_eq!(first, "CCSDS_AEM_VERS       = 2.0");
        }
        for l in m.kvn.lines() {
            assert!(l.len() <= 254 && l.is_ascii(), "{l}");
            assert!(
                !l.split_whitespace().any(|w| w.starts_with("-0.")
                    && w.trim_start_matches("-0.").bytes().all(|b| b == b'0')),
                "{l}"
            );
        }
        let keys: Vec<&str> = m
            .kvn
            .lines()
            .filter(|l| !l.starts_with("COMMENT"))
            .filter_map(|l| l.split_once(" = ").map(|(k, _)| k.trim()))
            .collect();
        let want: &[&str] = if m.file_name.ends_with(".oem") {
            &[
                "CCSDS_OEM_VERS",
                "CREATION_DATE",
                "ORIGINATOR",
                "OBJECT_NAME",
                "OBJECT_ID",
                "CENTER_NAME",
                "REF_FRAME",
                "TIME_SYSTEM",
                "START_TIME",
                "STOP_TIME",
                "INTERPOLATION",
                "INTERPOLATION_DEGREE",
            ]
        } else {
            &[
                "CCSDS_AEM_VERS",
                "CREATION_DATE",
                "ORIGINATOR",
                "OBJECT_NAME",
                "OBJECT_ID",
                "CENTER_NAME",
                "REF_FRAME_A",
                "REF_FRAME_B",
                "TIME_SYSTEM",
                "START_TIME",
                "STOP_TIME",
                "ATTITUDE_TYPE",
                "INTERPOLATION_METHOD",
                "INTERPOLATION_DEGREE",
            ]
        };
        assert_eq!(keys, want, "{}", m.file_name);
    }
    let rel = &msgs[4].kvn;
    assert!(rel.contains("REF_FRAME            = RSW_ROTATING"));
    assert!(rel.contains("CENTER_NAME          = RVDOCK-TARGET"));
    assert!(msgs[0]
        .kvn
        .contains("START_TIME           = 2026-01-01T00:00:00.000000000"));
    assert!(msgs[0]
        .kvn
        .contains("STOP_TIME            = 2026-01-01T00:00:04.900000000"));
    assert!(msgs[1].kvn.contains("DATA_START\n") && msgs[1].kvn.ends_with("DATA_STOP\n"));
}

/// ADM 2.0 annex F2.2: frame B from A by +90° about Z; "the X axis of frame B has
/// coordinates 0, 1, 0 in frame A"; Q1 = Q2 = 0, Q3 = QC = 0.7071; M_BA [1, 0, 0] = [0, −1, 0].
/// A body whose x axis points along ECI y is that B for A = EME2000: its body → ECI
/// quaternion must be written as that line.
#[test]
fn aem_quaternion_is_the_standards_example() {
    let mut r = one_servicer();
    let q_ib = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2);
    assert!((q_ib * Vector3::x() - Vector3::y()).norm() < 1e-15);
    assert!((q_ib.inverse() * Vector3::x() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
    for t in &mut r.target {
        t.q_body_to_eci = q_ib;
    }
    let kvn = target_aem(&r, &opts()).unwrap().to_kvn().unwrap();
    let line = kvn
        .lines()
        .find(|l| l.starts_with("2026-01-01T00:00:00.0"))
        .unwrap();
    assert_eq!(
        line,
        "2026-01-01T00:00:00.000000000 0.000000000000 0.000000000000 0.707106781187 0.707106781187"
    );
}

/// Two random runs through write → read: epochs exact (ns), positions to the 1 µm and
/// velocities to the 1 nm/s of the text, quaternions to 1e-12 with consecutive samples on one
/// hemisphere; the servicer's EME2000 states are [`servicer_eci_states`].
fn round_trip(r: &RunEphemeris) {
    let msgs = export(r, &opts()).unwrap();
    let get = |n: &str| &msgs.iter().find(|m| m.file_name == n).unwrap().kvn;
    let epochs: Vec<UtcEpoch> = r
        .target
        .iter()
        .map(|t| r.epoch.plus_seconds(t.t_s).unwrap())
        .collect();
    let check_oem = |name: &str, want: &[(Vector3<f64>, Vector3<f64>)]| {
        let oem = Oem::from_kvn(get(name)).unwrap();
        assert_eq!(oem.header.creation_date, opts().creation_date);
        assert_eq!(oem.header.originator, "RVDOCK");
        let seg = &oem.segments[0];
        assert_eq!(seg.metadata.start_time, epochs[0]);
        assert_eq!(seg.metadata.stop_time, *epochs.last().unwrap());
        assert_eq!(seg.states.len(), want.len());
        for ((s, e), (p, v)) in seg.states.iter().zip(&epochs).zip(want) {
            assert_eq!(s.epoch, *e);
            assert!(
                (s.position_m - p).amax() <= 0.5e-6 + 1e-9 * p.amax(),
                "{name}"
            );
            assert!(
                (s.velocity_mps - v).amax() <= 0.5e-9 + 1e-12 * v.amax(),
                "{name}"
            );
        }
    };
    let t: Vec<_> = r
        .target
        .iter()
        .map(|t| (t.position_eci_m, t.velocity_eci_mps))
        .collect();
    check_oem("target.oem", &t);
    for i in 0..r.servicers.len() {
        check_oem(
            &format!("servicer_{}.oem", i + 1),
            &servicer_eci_states(r, i).unwrap(),
        );
        let rel: Vec<_> = r.servicers[i]
            .iter()
            .map(|s| (s.position_lvlh_m, s.velocity_lvlh_mps))
            .collect();
        check_oem(&format!("servicer_{}_lvlh.oem", i + 1), &rel);
        let typed = relative_oem(r, i, &opts()).unwrap();
        assert_eq!(typed.segments[0].metadata.ref_frame, "RSW_ROTATING");
    }
    let check_aem = |name: &str, want: Vec<UnitQuaternion<f64>>| {
        let aem = Aem::from_kvn(get(name)).unwrap();
        let seg = &aem.segments[0];
        assert_eq!(
            (
                seg.metadata.ref_frame_a.as_str(),
                seg.metadata.ref_frame_b.as_str()
            ),
            ("EME2000", "SC_BODY_1")
        );
        let mut prev: Option<UnitQuaternion<f64>> = None;
        for ((s, e), q) in seg.states.iter().zip(&epochs).zip(want) {
            assert_eq!(s.epoch, *e);
            assert!(s.quaternion.angle_to(&q) < 2e-12, "{name}");
            let c = s.quaternion.coords;
            assert!((c - q.coords).amax() < 1e-12 || (c + q.coords).amax() < 1e-12);
            if let Some(p) = prev {
                assert!(
                    p.coords.dot(&s.quaternion.coords) >= 0.0,
                    "{name}: sign flip"
                );
            }
            prev = Some(s.quaternion);
        }
    };
    check_aem(
        "target.aem",
        r.target.iter().map(|t| t.q_body_to_eci).collect(),
    );
    for i in 0..r.servicers.len() {
        check_aem(
            &format!("servicer_{}.aem", i + 1),
            r.servicers[i].iter().map(|s| s.q_body_to_eci).collect(),
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    #[test]
    fn write_read_round_trip(
        p in prop::array::uniform3(-5e4f64..5e4),
        v in prop::array::uniform3(-5.0f64..5.0),
        w in prop::array::uniform3(-2.0f64..2.0),
        n in 2usize..40,
        dt in 0.01f64..30.0,
        start in 0u64..1_700_000_000,
    ) {
        let epoch = UtcEpoch::parse("1972-01-01T00:00:00Z").unwrap().plus_seconds(start as f64).unwrap();
        let r = run(
            &epoch.to_string(),
            n,
            dt,
            &[(Vector3::from(p), Vector3::from(v), Vector3::from(w)),
              (Vector3::new(1.0, 2.0, 3.0), Vector3::zeros(), Vector3::new(0.0, 3.0, 0.0))],
        );
        round_trip(&r);
    }
}

/// Over the 2016-12-31 leap second: the epochs read back are the written instants and the
/// labels pass through 23:59:60.
#[test]
fn leap_second_epochs() {
    let r = run(
        "2016-12-31T23:59:58.5Z",
        6,
        0.5,
        &[(Vector3::zeros(), Vector3::zeros(), Vector3::zeros())],
    );
    round_trip(&r);
    let kvn = &export(&r, &opts()).unwrap()[0].kvn;
    for want in [
        "2016-12-31T23:59:59.500000000 ",
        "2016-12-31T23:59:60.000000000 ",
        "2016-12-31T23:59:60.500000000 ",
        "2017-01-01T00:00:00.000000000 ",
    ] {
        assert!(kvn.contains(want), "{want}");
    }
}

#[test]
fn bad_inputs_are_errors_that_say_where() {
    let base = one_servicer();
    let msg = |r: &RunEphemeris| export(r, &opts()).unwrap_err().to_string();

    let mut r = base.clone();
    r.servicers[0].pop();
    assert_eq!(msg(&r), "servicer 1 has 49 samples, the target 50");

    let mut r = base.clone();
    r.servicers[0][7].position_lvlh_m.y = f64::NAN;
    assert_eq!(
        msg(&r),
        "servicer 1, sample 7 (t = 0.7000000000000001 s): position_lvlh_m is not finite"
    );

    let mut r = base.clone();
    r.target[3].t_s = r.target[2].t_s;
    assert!(msg(&r).starts_with("sample 3 (t = 0.2"), "{}", msg(&r));
    assert!(msg(&r).contains("does not increase"));

    // R_OI of another sample: the target state does not belong to it.
    let mut r = base.clone();
    r.target[5].q_eci_to_lvlh = r.target[9].q_eci_to_lvlh;
    assert!(matches!(
        export(&r, &opts()),
        Err(ExportError::FrameMismatch { sample: 5, .. })
    ));

    let mut r = base.clone();
    r.target[0].velocity_eci_mps = r.target[0].position_eci_m * 1e-3;
    assert!(matches!(
        export(&r, &opts()),
        Err(ExportError::Degenerate { sample: 0, .. })
    ));

    let mut r = base.clone();
    r.target.clear();
    r.servicers.clear();
    assert_eq!(msg(&r), "the run has no samples");

    let mut o = opts();
    o.originator = "Rvdock".into();
    assert_eq!(
        export(&base, &o).unwrap_err().to_string(),
        "target.oem: ORIGINATOR `Rvdock` mixes upper and lower case"
    );

    let r = RunEphemeris {
        epoch: UtcEpoch::parse("1972-01-01T00:00:01Z").unwrap(),
        ..base.clone()
    };
    let mut r2 = r.clone();
    r2.target[0].t_s = -5.0;
    assert!(msg(&r2).contains("1972"), "{}", msg(&r2));
}

/// The reader refuses what it does not read, naming the line.
#[test]
fn reader_errors_name_the_line() {
    let msgs = export(&one_servicer(), &opts()).unwrap();
    let oem = &msgs[0].kvn;
    let aem = &msgs[1].kvn;
    let e = |r: Result<(), rvdock_ccsds::ReadError>| r.unwrap_err().to_string();
    assert_eq!(
        e(
            Oem::from_kvn(&oem.replace("TIME_SYSTEM          = UTC", "TIME_SYSTEM = TAI"))
                .map(|_| ())
        ),
        "line 13: TIME_SYSTEM TAI: only UTC is read"
    );
    assert!(
        e(Oem::from_kvn(&oem.replace("OBJECT_ID", "OBJECT_IDX")).map(|_| ()))
            .contains("OBJECT_IDX is not a keyword")
    );
    let swapped = oem.replace(
        "OBJECT_NAME          = TARGET\nOBJECT_ID            = RVDOCK-TARGET",
        "OBJECT_ID = RVDOCK-TARGET\nOBJECT_NAME = TARGET",
    );
    assert!(e(Oem::from_kvn(&swapped).map(|_| ())).contains("out of the order"));
    assert!(e(
        Aem::from_kvn(&aem.replace("CCSDS_AEM_VERS       = 2.0", "CCSDS_AEM_VERS = 1.0"))
            .map(|_| ())
    )
    .contains("only 2.0 is read"));
    let bad_q = aem.replacen(" 0.0", " 0.5", 1);
    assert!(
        e(Aem::from_kvn(&bad_q).map(|_| ())).contains("norm"),
        "{}",
        e(Aem::from_kvn(&bad_q).map(|_| ()))
    );
    assert!(
        e(Aem::from_kvn(aem.trim_end_matches("DATA_STOP\n")).map(|_| ()))
            .contains("before DATA_STOP")
    );
}

"""Check rvdock's CCSDS messages with independent readers.

    python check_messages.py MESSAGE_DIR RUN_DIR [--kepler-servicers]

MESSAGE_DIR holds what `rvdock run --ccsds` or `rvdock export ccsds` wrote (target.oem,
target.aem, servicer_<i>.oem, servicer_<i>.aem, and with --relative servicer_<i>_lvlh.oem,
whose checks are skipped when absent); RUN_DIR
the run itself: scenario.toml (epoch, truth), target.csv (the target's ECI state, attitude
and R_OI as recorded) and trajectory.csv (each servicer's LVLH state and rotation vector),
read here with the csv module. Two readers that share no code with
rvdock read every message:

* the `oem` package (OEM; epochs through astropy, leap seconds from astropy-iers-data);
* Orekit (OEM and AEM; UTC−TAI from the same IERS Leap_Second.dat).

Checks, each against an oracle computed here (numpy) or by Orekit:

1. epochs: the elapsed time from the first data line equals the run's t (1 µs), across a leap
   second when the run has one;
2. target OEM = the target's ECI inputs; relative OEM = the servicer's LVLH inputs
   (1 mm, 1 µm/s);
3. servicer OEM = r_T + R_IO r, v_T + R_IO (ṙ + ω_O × r), with R_IO from the recorded R_OI
   quaternion and ω_O = [r (a·ẑ)/h, 0, h/r²] computed here (1 mm, 1 µm/s);
4. the same through Orekit's own local orbital frame: Orekit's reading of REF_FRAME
   RSW_ROTATING (LOFType.QSW) applied to the target's and servicer's EME2000 states gives the
   relative OEM (point-mass truth only: Orekit's frame rate has no J2 part);
5. AEM: Orekit's attitude (EME2000 → SC_BODY_1) maps the body axes to the columns of the
   recorded body → ECI matrix (1e-9), and its quaternion equals the recorded one up to sign;
6. Kepler: the target's OEM (and with --kepler-servicers each servicer's) agrees with a
   two-body propagation of its first state, by a Kepler-equation solver here and by Orekit's
   KeplerianPropagator (1 mm), at the epochs each reader gives.

Prints one line per check and the largest error; exits 1 if any check fails.
"""

import csv
import math
import pathlib
import sys

import numpy as np

MM = 1e-3
UMPS = 1e-6
Q_TOL = 1e-9
T_TOL = 1e-6

failures = []
passes = []


def report(name, err, tol, unit):
    ok = err <= tol
    print(f"{'ok  ' if ok else 'FAIL'} {name}: max error {err:.3e} {unit} (tolerance {tol:g})")
    (passes if ok else failures).append(name)


# ----------------------------------------------------------------------------- inputs


def read_inputs(run_dir):
    """The exporter's inputs, as the run recorded them."""
    import tomllib

    run_dir = pathlib.Path(run_dir)
    with open(run_dir / "scenario.toml", "rb") as f:
        sc = tomllib.load(f)
    orbit, sim = sc.get("orbit", {}), sc.get("sim", {})
    j2 = sim.get("truth", "nonlinear") == "nonlinear" and orbit.get("j2", False)

    def rows(name):
        with open(run_dir / name, newline="") as f:
            return list(csv.DictReader(f))

    def arr(rs, keys):
        return np.array([[float(r[k]) for k in keys] for r in rs])

    t = rows("target.csv")
    out = {"epoch": str(orbit.get("epoch", "2000-01-01T12:00:00Z")), "j2": j2}
    out["t"] = arr(t, ["t_s"])[:, 0]
    out["target"] = {
        "r": arr(t, ["eci_x_m", "eci_y_m", "eci_z_m"]),
        "v": arr(t, ["eci_vx_mps", "eci_vy_mps", "eci_vz_mps"]),
        "q": arr(t, ["qw", "qx", "qy", "qz"]),
        "r_oi": arr(t, ["r_oi_qw", "r_oi_qx", "r_oi_qy", "r_oi_qz"]),
    }
    by_id = {}
    for r in rows("trajectory.csv"):
        by_id.setdefault(int(r["id"]), []).append(r)
    out["servicers"] = []
    for i in range(1, len(by_id) + 1):
        s = by_id[i]
        assert len(s) == len(t), f"servicer {i}: {len(s)} rows, target.csv {len(t)}"
        out["servicers"].append(
            {
                "r": arr(s, ["x_m", "y_m", "z_m"]),
                "v": arr(s, ["vx_mps", "vy_mps", "vz_mps"]),
                "q": np.array([quat_of_rotation_vector(p) for p in arr(s, ["phi_x_rad", "phi_y_rad", "phi_z_rad"])]),
            }
        )
    return out


def quat_of_rotation_vector(phi):
    """(w, x, y, z) of the rotation by |phi| about phi / |phi|."""
    th = float(np.linalg.norm(phi))
    if th < 1e-12:
        return np.array([1.0, *(0.5 * phi)]) / np.sqrt(1.0 + 0.25 * th * th)
    return np.array([math.cos(th / 2), *(math.sin(th / 2) * phi / th)])


def rot(q):
    """Active rotation matrix of unit quaternion (w, x, y, z): v' = R v."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


MU = 3.986004418e14
R_E = 6378137.0
J2 = 1.08262668e-3


def gravity(r, j2):
    rn = np.linalg.norm(r)
    a = -MU * r / rn**3
    if j2:
        k = -1.5 * J2 * MU * R_E**2 / rn**5
        s = r[2] ** 2 / rn**2
        a = a + k * np.array([r[0] * (1 - 5 * s), r[1] * (1 - 5 * s), r[2] * (3 - 5 * s)])
    return a


def servicer_eci(inp, s):
    """r_I = r_T + R_IO r, v_I = v_T + R_IO (ṙ + ω_O × r)."""
    T = inp["target"]
    rs, vs = [], []
    for k in range(len(inp["t"])):
        r_t, v_t = T["r"][k], T["v"][k]
        r_io = rot(T["r_oi"][k]).T  # R_OI is ECI → LVLH; its transpose maps LVLH → ECI
        h = np.cross(r_t, v_t)
        hn, rn = np.linalg.norm(h), np.linalg.norm(r_t)
        z = h / hn
        omega = np.array([rn * gravity(r_t, inp["j2"]) @ z / hn, 0.0, hn / rn**2])
        rho, rho_dot = s["r"][k], s["v"][k]
        rs.append(r_t + r_io @ rho)
        vs.append(v_t + r_io @ (rho_dot + np.cross(omega, rho)))
    return np.array(rs), np.array(vs)


# ----------------------------------------------------------------------------- Kepler


def kepler(r0, v0, dt, mu):
    """Two-body state after dt (elliptic), from the Kepler equation (Newton)."""
    r0n = np.linalg.norm(r0)
    h = np.cross(r0, v0)
    e_vec = np.cross(v0, h) / mu - r0 / r0n
    e = np.linalg.norm(e_vec)
    a = 1.0 / (2.0 / r0n - v0 @ v0 / mu)
    n = math.sqrt(mu / a**3)
    p_hat = e_vec / e
    q_hat = np.cross(h / np.linalg.norm(h), p_hat)
    # Eccentric anomaly at t0 from r0 in the perifocal frame.
    x0, y0 = r0 @ p_hat, r0 @ q_hat
    b = a * math.sqrt(1 - e * e)
    E0 = math.atan2(y0 / b, x0 / a + e)
    M = E0 - e * math.sin(E0) + n * dt
    E = M
    for _ in range(50):
        dE = (E - e * math.sin(E) - M) / (1 - e * math.cos(E))
        E -= dE
        if abs(dE) < 1e-15:
            break
    cE, sE = math.cos(E), math.sin(E)
    r = a * (cE - e) * p_hat + b * sE * q_hat
    rn = a * (1 - e * cE)
    v = (-a * n * a * sE / rn) * p_hat + (b * n * a * cE / rn) * q_hat
    return r, v


# ----------------------------------------------------------------------------- readers


def read_oem_pkg(path):
    from oem import OrbitEphemerisMessage

    m = OrbitEphemerisMessage.open(str(path))
    seg = m.segments[0]
    st = list(seg.states)
    t0 = st[0].epoch
    t = np.array([(s.epoch - t0).to_value("s") for s in st])
    r = np.array([s.position for s in st]) * 1e3
    v = np.array([s.velocity for s in st]) * 1e3
    return seg.metadata, t, r, v


class Orekit:
    """Orekit with UTC−TAI from an IERS leap-second file and a stand-in Earth (origin and GM,
    all an EME2000 ephemeris centred on EARTH needs), since orekit-data is not on PyPI."""

    def __init__(self, leap_second_file):
        import orekit_jpype

        orekit_jpype.initVM()
        from java.util import ArrayList
        from jpype import JImplements, JOverride
        from org.orekit.bodies import CelestialBody, CelestialBodyFactory, CelestialBodyLoader
        from org.orekit.data import DataContext
        from org.orekit.frames import FramesFactory
        from org.orekit.time import DateComponents, OffsetModel, UTCTAIOffsetsLoader
        from org.orekit.utils import PVCoordinates, TimeStampedPVCoordinates

        rows = []
        for line in open(leap_second_file):
            if line.startswith("#") or not line.strip():
                continue
            _mjd, d, m, y, off = line.split()
            rows.append((int(y), int(m), int(d), int(off)))

        @JImplements(UTCTAIOffsetsLoader)
        class Leaps:
            @JOverride
            def loadOffsets(self):
                out = ArrayList()
                for y, m, d, off in rows:
                    out.add(OffsetModel(DateComponents(y, m, d), off))
                return out

        @JImplements(CelestialBody)
        class Earth:
            @JOverride
            def getInertiallyOrientedFrame(self):
                return FramesFactory.getGCRF()

            @JOverride
            def getBodyOrientedFrame(self):
                return FramesFactory.getGCRF()

            @JOverride
            def getName(self):
                return "Earth"

            @JOverride
            def getGM(self):
                return MU

            @JOverride
            def getPVCoordinates(self, date, frame):
                zero = TimeStampedPVCoordinates(date, PVCoordinates.ZERO)
                return FramesFactory.getGCRF().getTransformTo(frame, date).transformPVCoordinates(zero)

            @JOverride
            def getPosition(self, date, frame):
                raise NotImplementedError("not used")

        @JImplements(CelestialBodyLoader)
        class EarthLoader:
            @JOverride
            def loadCelestialBody(self, name):
                return Earth()

        ctx = DataContext.getDefault()
        ctx.getTimeScales().addUTCTAIOffsetsLoader(Leaps())
        ctx.getCelestialBodies().addCelestialBodyLoader(CelestialBodyFactory.EARTH, EarthLoader())
        self._keep = (Leaps, Earth, EarthLoader)

    def oem(self, path):
        from org.orekit.data import DataSource
        from org.orekit.files.ccsds.ndm import ParserBuilder

        # The centre of a relative OEM is a spacecraft: Orekit needs the μ of the orbit.
        m = ParserBuilder().withMu(MU).buildOemParser().parseMessage(DataSource(str(path)))
        seg = m.getSegments().get(0)
        c = list(seg.getCoordinates())
        d0 = c[0].getDate()
        t = np.array([x.getDate().durationFrom(d0) for x in c])
        r = np.array([[x.getPosition().getX(), x.getPosition().getY(), x.getPosition().getZ()] for x in c])
        v = np.array([[x.getVelocity().getX(), x.getVelocity().getY(), x.getVelocity().getZ()] for x in c])
        return seg.getMetadata(), c, t, r, v

    def aem(self, path):
        from org.orekit.data import DataSource
        from org.orekit.files.ccsds.ndm import ParserBuilder

        m = ParserBuilder().buildAemParser().parseMessage(DataSource(str(path)))
        seg = m.getSegments().get(0)
        return seg.getMetadata(), list(seg.getAngularCoordinates())


# ----------------------------------------------------------------------------- checks


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    kepler_servicers = "--kepler-servicers" in sys.argv
    d = pathlib.Path(args[0])
    inp = read_inputs(args[1])
    t_in = inp["t"] - inp["t"][0]
    n = len(inp["servicers"])
    print(f"{d}: epoch {inp['epoch']}, {len(t_in)} samples, {n} servicers, j2 {inp['j2']}")

    from astropy.utils import iers

    iers.conf.auto_download = False
    import astropy_iers_data

    leap_file = pathlib.Path(astropy_iers_data.__file__).parent / "data" / "Leap_Second.dat"
    ok = Orekit(leap_file)

    def err(a, b):
        return float(np.max(np.linalg.norm(a - b, axis=1)))

    T = inp["target"]
    expected = {"target.oem": (T["r"], T["v"])}
    for i, s in enumerate(inp["servicers"], 1):
        expected[f"servicer_{i}.oem"] = servicer_eci(inp, s)
        if (d / f"servicer_{i}_lvlh.oem").exists():
            expected[f"servicer_{i}_lvlh.oem"] = (s["r"], s["v"])
        else:
            print(f"skip   servicer_{i}_lvlh.oem: not written (an export without --relative)")

    read = {}
    for name, (r_want, v_want) in expected.items():
        meta, t, r, v = read_oem_pkg(d / name)
        report(f"oem    {name} epochs", float(np.max(np.abs(t - t_in))), T_TOL, "s")
        report(f"oem    {name} position", err(r, r_want), MM, "m")
        report(f"oem    {name} velocity", err(v, v_want), UMPS, "m/s")
        ometa, coords, t2, r2, v2 = ok.oem(d / name)
        report(f"orekit {name} epochs", float(np.max(np.abs(t2 - t_in))), T_TOL, "s")
        report(f"orekit {name} position", err(r2, r_want), MM, "m")
        report(f"orekit {name} velocity", err(v2, v_want), UMPS, "m/s")
        read[name] = (ometa, coords, t, r, v, t2, r2, v2)

    # 4. Orekit's local orbital frame for RSW_ROTATING.
    from org.orekit.files.ccsds.definitions import OrbitRelativeFrame

    for i in range(1, n + 1):
        name = f"servicer_{i}_lvlh.oem"
        if name not in read:
            continue
        meta = read[name][0]
        frame = meta.getReferenceFrame().getName()
        lof = OrbitRelativeFrame.valueOf(frame).getLofType()
        if inp["j2"]:
            print(f"skip   {name} through Orekit's {lof}: its frame rate has no J2 part")
            continue
        tc = read["target.oem"][1]
        sc = read[f"servicer_{i}.oem"][1]
        rel_r, rel_v = [], []
        for a, b in zip(tc, sc):
            tf = lof.transformFromInertial(a.getDate(), a)
            p = tf.transformPVCoordinates(b)
            rel_r.append([p.getPosition().getX(), p.getPosition().getY(), p.getPosition().getZ()])
            rel_v.append([p.getVelocity().getX(), p.getVelocity().getY(), p.getVelocity().getZ()])
        s = inp["servicers"][i - 1]
        report(f"orekit {frame}={lof} of servicer_{i}.oem - target.oem vs {name} position",
               err(np.array(rel_r), s["r"]), MM, "m")
        report(f"orekit {frame}={lof} of servicer_{i}.oem - target.oem vs {name} velocity",
               err(np.array(rel_v), s["v"]), UMPS, "m/s")

    # 5. AEM through Orekit.
    from org.hipparchus.geometry.euclidean.threed import Vector3D

    bodies = [("target.aem", T["q"])] + [
        (f"servicer_{i}.aem", s["q"]) for i, s in enumerate(inp["servicers"], 1)
    ]
    for name, q_in in bodies:
        meta, ac = ok.aem(d / name)
        ends = meta.getEndpoints()
        if not ends.isExternal2SpacecraftBody() or ends.getExternalFrame().getName() != "EME2000":
            failures.append(f"{name} endpoints {ends}")
            print(f"FAIL {name}: Orekit reads the rotation as {ends}")
            continue
        t = np.array([a.getDate().durationFrom(ac[0].getDate()) for a in ac])
        report(f"orekit {name} epochs", float(np.max(np.abs(t - t_in))), T_TOL, "s")
        axis_err, q_err = 0.0, 0.0
        for a, q in zip(ac, q_in):
            rot_o = a.getRotation()
            R = rot(q)  # body → ECI: columns are the body axes in ECI
            for j, e in enumerate([Vector3D.PLUS_I, Vector3D.PLUS_J, Vector3D.PLUS_K]):
                b = rot_o.applyInverseTo(e)  # Orekit: EME2000 → body; inverse maps body axes
                axis_err = max(axis_err, float(np.max(np.abs([b.getX(), b.getY(), b.getZ()] - R[:, j]))))
            qo = np.array([rot_o.getQ0(), rot_o.getQ1(), rot_o.getQ2(), rot_o.getQ3()])
            q_err = max(q_err, min(np.max(np.abs(qo - q)), np.max(np.abs(qo + q))))
        report(f"orekit {name} body axes in EME2000", axis_err, Q_TOL, "")
        report(f"orekit {name} quaternion (up to sign)", q_err, Q_TOL, "")

    # 6. Kepler propagation of the first state.
    if inp["j2"]:
        print("skip   Kepler checks: the truth has J2")
    else:
        from org.orekit.frames import FramesFactory
        from org.orekit.orbits import CartesianOrbit
        from org.orekit.propagation.analytical import KeplerianPropagator

        names = ["target.oem"] + ([f"servicer_{i}.oem" for i in range(1, n + 1)] if kepler_servicers else [])
        for name in names:
            _m, coords, t, r, v, t2, r2, v2 = read[name]
            kr = np.array([kepler(r[0], v[0], dt, MU)[0] for dt in t])
            report(f"kepler {name} (oem reader, Kepler equation) position", err(kr, r), MM, "m")
            orbit = CartesianOrbit(coords[0], FramesFactory.getEME2000(), MU)
            prop = KeplerianPropagator(orbit)
            pr = []
            for c in coords:
                p = prop.propagate(c.getDate()).getPVCoordinates().getPosition()
                pr.append([p.getX(), p.getY(), p.getZ()])
            report(f"kepler {name} (Orekit reader, KeplerianPropagator) position", err(np.array(pr), r2), MM, "m")

    print(f"{len(passes)} passed, {len(failures)} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

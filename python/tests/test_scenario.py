"""rvdock.Scenario: loading, field access, and the CLI's validation and messages."""

import copy
import subprocess

import pytest

import rvdock
from conftest import SCENARIOS


def cli_error(cli, path) -> str:
    """The message `rvdock run PATH` prints for an invalid scenario (without `error: `)."""
    p = subprocess.run([str(cli), "run", str(path), "--out", str(path.parent / "never"),
                        "--no-figures"], capture_output=True, text=True)
    assert p.returncode != 0
    line = p.stderr.strip()
    assert line.startswith("error: "), line
    return line[len("error: "):]


def test_paper_is_the_shipped_file():
    a = rvdock.Scenario.paper().to_dict()
    b = rvdock.Scenario.from_toml(SCENARIOS / "paper.toml").to_dict()
    assert a == b
    assert rvdock.Scenario.paper().name == "paper"
    assert rvdock.Scenario.paper().servicer_ids == [1, 2, 3]


def test_toml_and_dict_round_trip():
    sc = rvdock.Scenario.from_toml(SCENARIOS / "paper-mc.toml")
    again = rvdock.Scenario.from_toml(sc.to_toml())
    assert again.to_dict() == sc.to_dict()
    assert again.source == "<string>"
    assert rvdock.Scenario.from_dict(sc.to_dict()).to_dict() == sc.to_dict()
    assert sc["dispersion"] == again["dispersion"]


def test_get_and_set_fields():
    sc = rvdock.Scenario.paper()
    assert sc["controller.horizon"] == 11
    sc["controller.horizon"] = 12
    assert sc["controller.horizon"] == 12
    sc["sim.duration_s"] = 30  # an int on a float field becomes a float
    assert sc["sim.duration_s"] == 30.0 and isinstance(sc["sim.duration_s"], float)
    sc["servicers[1].docking_port_m"] = (0.0, -1.2, 0.0)
    assert sc["servicers[1].docking_port_m"] == [0.0, -1.2, 0.0]
    assert "controller.horizon" in sc and "controller.nothing" not in sc
    # Optional fields at their default are absent.
    assert sc.get("controller.kv") is None
    assert sc.get("controller.kv", 1.5) == 1.5
    sc["controller.kv"] = 1.4
    assert sc["controller.kv"] == 1.4
    del sc["controller.kv"]
    assert sc.get("controller.kv") is None
    # A copy is independent.
    c = sc.copy()
    c["controller.horizon"] = 13
    assert sc["controller.horizon"] == 12
    d = copy.deepcopy(sc)
    d["controller.horizon"] = 14
    assert sc["controller.horizon"] == 12


def test_numpy_values_are_accepted():
    np = pytest.importorskip("numpy")
    sc = rvdock.Scenario.paper()
    sc["servicers[0].initial_position_m"] = np.array([20.0, -10.0, 5.0])
    assert sc["servicers[0].initial_position_m"] == [20.0, -10.0, 5.0]
    sc["controller.horizon"] = np.int64(10)
    assert sc["controller.horizon"] == 10


@pytest.mark.parametrize(
    "path, value, text",
    [
        ("controller.horizon", 0, "horizon = 0"),
        ("sim.duration_s", float("nan"), "duration_s = nan"),
        ("sim.integrator_dt_s", 0.03, "integrator_dt_s = 0.03"),
        ("servicer_defaults.mass_kg", -1.0, "mass_kg = -1.0"),
    ],
)
def test_invalid_values_raise_the_cli_message(cli, tmp_path, path, value, text):
    """A rejected value gives the message the CLI gives for the same file."""
    sc = rvdock.Scenario.paper()
    before = sc.to_dict()
    with pytest.raises(ValueError) as e:
        sc[path] = value
    assert sc.to_dict() == before  # unchanged
    # The same value in a file, loaded by the CLI and by Scenario.from_toml.
    section, key = path.split(".")
    lines = rvdock.Scenario.paper().to_toml().splitlines()
    start = lines.index(f"[{section}]")
    for i in range(start + 1, len(lines)):
        if lines[i].startswith(f"{key} ="):
            lines[i] = text
            break
    else:
        raise AssertionError(f"{path} not in the TOML")
    bad = tmp_path / "bad.toml"
    bad.write_text("\n".join(lines) + "\n")
    want = cli_error(cli, bad)
    with pytest.raises(ValueError) as from_file:
        rvdock.Scenario.from_toml(bad)
    assert str(from_file.value) == want
    # Set in memory, the message names the scenario's source instead of the file.
    assert str(e.value) == want.replace(str(bad), "<embedded paper scenario>")
    assert f"field `{path}`" in want


def test_type_and_unknown_field_errors():
    sc = rvdock.Scenario.paper()
    with pytest.raises(ValueError, match="invalid type: string"):
        sc["controller.horizon"] = "eleven"
    with pytest.raises(ValueError, match="unknown field `horizn`"):
        sc["controller.horizn"] = 3
    with pytest.raises(ValueError, match="invalid length 4"):
        sc["servicers[0].docking_port_m"] = [0.0, 1.0, 2.0, 3.0]
    with pytest.raises(TypeError, match="controller.horizon: None"):
        sc["controller.horizon"] = None
    with pytest.raises(TypeError, match="expected a number"):
        sc["controller.horizon"] = object()
    with pytest.raises(KeyError, match="no such field"):
        sc["controller.nothing"]
    with pytest.raises(IndexError, match="out of range"):
        sc["servicers[7].mass_kg"]
    with pytest.raises(KeyError, match="index"):
        sc["servicers.mass_kg"]
    with pytest.raises(KeyError, match="unclosed"):
        sc["servicers[0.mass_kg"]


def test_from_toml_errors(tmp_path):
    with pytest.raises(OSError, match="cannot read the scenario"):
        rvdock.Scenario.from_toml(tmp_path / "missing.toml")
    with pytest.raises(ValueError, match="<string>"):
        rvdock.Scenario.from_toml("name = 'x'\n")  # no servicers
    with pytest.raises(TypeError, match="path_or_text"):
        rvdock.Scenario.from_toml(42)


def test_servicers_can_be_replaced():
    sc = rvdock.Scenario.paper()
    sc["servicers"] = sc["servicers"][:1]
    sc["obstacles"] = []
    assert sc.servicer_ids == [1]
    assert sc["obstacles"] == []

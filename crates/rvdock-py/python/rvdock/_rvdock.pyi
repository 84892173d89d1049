"""Type stubs of the native module ``rvdock._rvdock`` (re-exported by ``rvdock``)."""

import os
from typing import Any, Mapping, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt

_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]

__all__ = [
    "Agent",
    "Command",
    "McResult",
    "Measurements",
    "RunResult",
    "Scenario",
    "StateMessage",
    "TARGET_COLUMNS",
    "TRAJECTORY_COLUMNS",
    "__version__",
    "_panic_inside_guard",
    "mc",
    "run",
]

__version__: str
TRAJECTORY_COLUMNS: list[str]
"""The column names of ``trajectory.csv``, in order (keys of ``RunResult.trajectory``)."""
TARGET_COLUMNS: list[str]
"""The column names of ``target.csv``, in order (keys of ``RunResult.target``)."""

@final
class Scenario:
    """A validated rvdock scenario.

    Fields are read and set by their TOML path, as in the scenario file and in rvdock's
    validation errors: ``"controller.horizon"``, ``"sim.duration_s"``,
    ``"servicers[0].docking_port_m"`` (0-based), ``"faults.navigation[0].start_s"``.
    Setting validates the whole scenario as ``rvdock run FILE`` would and raises
    ``ValueError`` with the CLI's message; a rejected value leaves the scenario unchanged.
    An integer set on a float field becomes a float. ``del sc[path]`` returns an optional
    field to its default.
    """

    @staticmethod
    def paper() -> Scenario:
        """The paper scenario (``scenarios/paper.toml``, embedded)."""
    @staticmethod
    def from_toml(path_or_text: Union[str, os.PathLike[str]]) -> Scenario:
        """A scenario from a TOML file, or from TOML text (a ``str`` holding a newline or ``=``).

        Raises ``ValueError`` (invalid scenario, the CLI's message) or ``OSError`` (unreadable
        file).
        """
    @staticmethod
    def from_dict(d: Mapping[str, Any], source: str = "<dict>") -> Scenario:
        """A scenario from a dict of the file's tables (as ``to_dict()`` returns)."""
    def to_toml(self) -> str:
        """The scenario as TOML, every default written out."""
    def to_dict(self) -> dict[str, Any]:
        """The scenario as a dict of the file's tables, every default written out."""
    def copy(self) -> Scenario:
        """An independent copy."""
    def __copy__(self) -> Scenario: ...
    def __deepcopy__(self, memo: Any) -> Scenario: ...
    def __getitem__(self, path: str, /) -> Any:
        """The field at ``path``; ``KeyError`` / ``IndexError`` when absent."""
    def get(self, path: str, default: Any = None) -> Any:
        """The field at ``path``, or ``default`` when absent (an optional field at its default)."""
    def __setitem__(self, path: str, value: Any, /) -> None:
        """Set and validate; ``ValueError`` with the CLI's message when rejected."""
    def __delitem__(self, path: str, /) -> None:
        """Remove the field (an optional field returns to its default)."""
    def __contains__(self, path: str, /) -> bool: ...
    @property
    def name(self) -> str:
        """The scenario name."""
    @property
    def source(self) -> str:
        """Where the scenario came from, as error messages name it."""
    @property
    def servicer_ids(self) -> list[int]:
        """The servicers' 1-based ids, in file order."""

@final
class RunResult:
    """The result of ``run``."""

    @property
    def summary(self) -> dict[str, Any]:
        """``summary.json`` as a dict (docs/outputs.md)."""
    def summary_json(self) -> str:
        """``summary.json`` as text, as ``rvdock run`` writes it."""
    @property
    def trajectory(self) -> dict[str, np.ndarray]:
        """One array per column of ``trajectory.csv`` (rows: MPC steps × servicers, by time then id).

        Float columns at full precision; ``mpc_status``, ``nav_status`` and ``fault`` are string
        arrays; ``id``, ``qp_iterations`` and ``drifting_neighbours`` int64.
        """
    @property
    def target(self) -> dict[str, _FloatArray]:
        """One array per column of ``target.csv`` (one row per MPC step)."""
    @property
    def out(self) -> Optional[str]:
        """The directory written (``out=``), or ``None``."""
    def to_pandas(self, table: str = "trajectory") -> Any:
        """``"trajectory"`` or ``"target"`` as a ``pandas.DataFrame`` (needs pandas)."""
    def plot(self, dir: Union[str, os.PathLike[str]]) -> None:
        """Not available in this build (raises ``NotImplementedError``): use ``rvdock plot DIR``."""

@final
class McResult:
    """The result of ``mc``."""

    @property
    def summary(self) -> dict[str, Any]:
        """``mc_summary.json`` as a dict."""
    @property
    def runs(self) -> dict[str, np.ndarray]:
        """One array per column of ``runs.csv``, one entry per run in run order.

        ``status``/``error`` strings, ``docked_all``/``s{i}_docked`` bool, ``seed`` uint64,
        counts int64, every other column float64 (NaN for an empty cell).
        """
    def runs_csv(self) -> str:
        """``runs.csv`` as text, byte for byte what ``rvdock mc`` writes."""
    @property
    def wall_s(self) -> float:
        """Wall-clock time of the campaign (s)."""
    @property
    def jobs(self) -> int:
        """Worker threads used."""
    @property
    def out(self) -> Optional[str]:
        """The directory written (``out=``), or ``None``."""
    def to_pandas(self) -> Any:
        """The per-run table as a ``pandas.DataFrame`` (needs pandas)."""
    def __len__(self) -> int: ...

def run(
    scenario: Scenario,
    out: Optional[Union[str, os.PathLike[str]]] = None,
    *,
    force: bool = False,
) -> RunResult:
    """Simulate ``scenario`` (the closed loop of ``rvdock run``).

    With ``out``, also write summary.json, trajectory.csv, target.csv and scenario.toml
    there (no figures); a non-empty directory needs ``force=True``. Releases the GIL.
    """

def mc(
    scenario: Scenario,
    runs: int,
    seed: int,
    jobs: Optional[int] = None,
    *,
    out: Optional[Union[str, os.PathLike[str]]] = None,
) -> McResult:
    """A Monte Carlo campaign (``rvdock mc SCENARIO --runs RUNS --seed SEED``).

    ``jobs=None``: one thread per core; the rows do not depend on it. With ``out``, also
    write runs.csv, mc_summary.json, campaign.json and scenario.toml. Releases the GIL.
    """

@final
class Measurements:
    """What one servicer's sensors deliver at one control tick (every field optional).

    Positions and velocities: the servicer's state relative to the target in the target's
    LVLH frame (x radial, y along-track, z orbit normal), velocity as the rotating-frame
    derivative (Basilisk's ``rv2hill``). Attitudes: 3×3 rotation matrices body → ECI
    (``[BN]ᵀ``). Rates in the own body frame (the target's in its body frame).
    ``lvlh_r_oi`` is ECI → LVLH (Basilisk's ``hillFrame`` ``[HN]``); ``lvlh_omega_radps`` and
    ``lvlh_omega_dot_radps2`` are the frame's rate and its derivative in LVLH coordinates;
    give all three or none. A NaN is passed on: the agent rejects that measurement.
    """

    def __new__(
        cls,
        *,
        position_m: Optional[_ArrayLike] = None,
        velocity_mps: Optional[_ArrayLike] = None,
        attitude: Optional[_ArrayLike] = None,
        angular_velocity_radps: Optional[_ArrayLike] = None,
        target_attitude: Optional[_ArrayLike] = None,
        target_angular_velocity_radps: Optional[_ArrayLike] = None,
        target_angular_acceleration_radps2: Optional[_ArrayLike] = None,
        lvlh_r_oi: Optional[_ArrayLike] = None,
        lvlh_omega_radps: Optional[_ArrayLike] = None,
        lvlh_omega_dot_radps2: Optional[_ArrayLike] = None,
    ) -> Measurements: ...
    @property
    def complete(self) -> bool:
        """Every field present."""
    @property
    def position_m(self) -> Optional[_FloatArray]: ...
    @property
    def velocity_mps(self) -> Optional[_FloatArray]: ...
    @property
    def attitude(self) -> Optional[_FloatArray]: ...
    @property
    def angular_velocity_radps(self) -> Optional[_FloatArray]: ...
    @property
    def target_attitude(self) -> Optional[_FloatArray]: ...
    @property
    def target_angular_velocity_radps(self) -> Optional[_FloatArray]: ...
    @property
    def target_angular_acceleration_radps2(self) -> Optional[_FloatArray]: ...
    @property
    def lvlh_r_oi(self) -> Optional[_FloatArray]: ...
    @property
    def lvlh_omega_radps(self) -> Optional[_FloatArray]: ...
    @property
    def lvlh_omega_dot_radps2(self) -> Optional[_FloatArray]: ...

@final
class StateMessage:
    """A servicer's broadcast: its LVLH position and velocity, its docking port, the point it
    tracks now (``aim_m``, target body; the port when not given), the age (s)."""

    def __new__(
        cls,
        position_m: _ArrayLike,
        velocity_mps: _ArrayLike,
        docking_port_m: _ArrayLike,
        *,
        aim_m: Optional[_ArrayLike] = None,
        age_s: float = 0.0,
    ) -> StateMessage: ...
    def aged(self, dt_s: float) -> StateMessage:
        """The same message ``dt_s`` older (a link's latency)."""
    @property
    def position_m(self) -> _FloatArray: ...
    @property
    def velocity_mps(self) -> _FloatArray: ...
    @property
    def docking_port_m(self) -> _FloatArray: ...
    @property
    def aim_m(self) -> _FloatArray: ...
    @property
    def age_s(self) -> float: ...

@final
class Command:
    """The inner-loop command of one control tick, before saturation."""

    @property
    def force_body_n(self) -> _FloatArray:
        """Body force (N), shape (3,)."""
    @property
    def torque_body_nm(self) -> _FloatArray:
        """Body torque (N m), shape (3,)."""
    @property
    def error(self) -> _FloatArray:
        """Tracking error ``[Δr, Δṙ, Δφ, Δω]``, shape (12,)."""

@final
class Agent:
    """One servicer's flight software (navigation guard, dual-loop MPC, neighbour trackers).

    Built from the scenario's configuration of servicer ``id`` (1-based); at run time it sees
    only ``Measurements``, neighbour ``StateMessage``s and what its actuators applied. Per
    control tick ``k`` (``t = k * control_dt_s``)::

        agent.sense(t, measurements)
        if k % agent.substeps == 0:                       # MPC tick: exchange, then plan
            agent.plan(t, {j: msg_j for the neighbours j})
        cmd = agent.command()
        f = np.clip(cmd.force_body_n, -agent.max_force_n, agent.max_force_n)
        tau = np.clip(cmd.torque_body_nm, -agent.max_torque_nm, agent.max_torque_nm)
        # ... apply f, tau over control_dt_s in your simulator ...
        agent.applied(f, tau, agent.control_dt_s)
    """

    def __new__(cls, scenario: Scenario, id: int) -> Agent: ...
    def sense(self, t_s: float, measurements: Optional[Measurements]) -> str:
        """Navigation update; returns ``"measured"``, ``"dead_reckoned"``, ``"rejected"`` or ``"lost"``."""
    def state_message(self) -> Optional[StateMessage]:
        """The broadcast of this MPC tick (``None`` while navigation is lost)."""
    def plan(
        self,
        t_s: float,
        inbox: Union[
            None, Mapping[int, Optional[StateMessage]], Sequence[Optional[StateMessage]]
        ] = None,
    ) -> dict[str, Any]:
        """One MPC tick; ``inbox`` by sender id, or one slot per neighbour in ``neighbour_ids`` order.

        Returns ``state``, ``planned``, ``plan_us``, ``holding_radius_m``,
        ``drifting_neighbours``, ``max_neighbour_age_s``, ``qp_status``, ``qp_iterations``,
        ``max_slack``, ``assembly_us``, ``solve_us``, ``correction`` (the last six ``None``
        when the MPC did not run).
        """
    def command(self) -> Command:
        """The inner-loop command (before saturation) at this control tick."""
    def applied(self, force_body_n: _ArrayLike, torque_body_nm: _ArrayLike, dt_s: float) -> None:
        """What the actuators applied over the next ``dt_s`` (after saturation)."""
    @property
    def id(self) -> int: ...
    @property
    def neighbour_ids(self) -> list[int]: ...
    @property
    def docking_port_m(self) -> _FloatArray: ...
    @property
    def max_force_n(self) -> float: ...
    @property
    def max_torque_nm(self) -> float: ...
    @property
    def mpc_dt_s(self) -> float: ...
    @property
    def control_dt_s(self) -> float: ...
    @property
    def substeps(self) -> int: ...
    @property
    def nav_status(self) -> str: ...
    @property
    def holding_radius_m(self) -> float: ...
    @property
    def correction(self) -> _FloatArray: ...
    @property
    def rejected_messages(self) -> int: ...
    @property
    def estimate(self) -> Optional[dict[str, _FloatArray]]: ...

def _panic_inside_guard(message: str) -> None:
    """Panic inside the guard every call runs under: raises ``RuntimeError`` (for the tests)."""

"""rvdock: decentralized guidance and control for multi-servicer docking with a tumbling target.

Scenarios, closed-loop runs, Monte Carlo campaigns, and each servicer's flight software as an
object you can fly in your own simulator:

>>> import rvdock
>>> sc = rvdock.Scenario.paper()
>>> sc["controller.horizon"] = 12          # validated as the CLI validates a file
>>> result = rvdock.run(sc)
>>> result.summary["docked_all"]
True
>>> result.trajectory["x_m"]               # NumPy arrays, columns of trajectory.csv
array([...])
>>> campaign = rvdock.mc(rvdock.Scenario.from_toml("scenarios/paper-mc.toml"), runs=20, seed=1)
>>> agent = rvdock.Agent(sc, 1)            # servicer 1's flight software

The native extension is ``rvdock._rvdock``; every name is re-exported here. Bad arguments
raise ``TypeError`` or ``ValueError`` naming the argument; an invalid scenario value raises
``ValueError`` with the CLI's message (file, field, value, reason).
"""

from ._rvdock import (
    TARGET_COLUMNS,
    TRAJECTORY_COLUMNS,
    Agent,
    Command,
    McResult,
    Measurements,
    RunResult,
    Scenario,
    StateMessage,
    __version__,
    mc,
    run,
)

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
    "mc",
    "run",
]

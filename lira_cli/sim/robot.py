"""``python -m lira_cli.sim.robot``, the simulated robot's command as earlier releases named
it: the robot now lives in :mod:`lira_cli.robots` (``python -m lira_cli.robots``)."""

import runpy

if __name__ == "__main__":
    runpy.run_module("lira_cli.robots", run_name="__main__")

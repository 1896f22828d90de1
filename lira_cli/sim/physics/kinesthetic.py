"""``python -m lira_cli.sim.physics.kinesthetic``, the kinesthetic recorder's command as the
last round named it: it now lives in :mod:`lira_cli.robots.physics.kinesthetic`."""

import runpy

if __name__ == "__main__":
    runpy.run_module("lira_cli.robots.physics.kinesthetic", run_name="__main__")

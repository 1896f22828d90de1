"""Old names kept running: the physical robot now lives in :mod:`lira_cli.robots.physics`."""

"""The simulated robots lira is tried against, apart from the simulator of the sample data
(:mod:`lira_cli.sim`, whose tasks and scenes they set up): a robot behind a Foxglove
WebSocket server (``robot``), its teachers' hands (``hands``), the kinematic arm (``arm``)
and the physical Panda in MuJoCo (``physics``); ``python -m lira_cli.robots`` serves one."""

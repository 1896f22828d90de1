"""The physical simulated robot: a Franka Panda in MuJoCo under franka_ros's Cartesian impedance
law (``pip install "lira-cli[sim]"``). ``panda`` builds the model, ``impedance`` is the
controller, ``robot`` steps them at 1 kHz with a teacher's hand as a force."""

"""Live: a Foxglove WebSocket client (``foxglove_bridge``) as a source of the messages a
recording gives, and the robot loop of ``lira query --robot``.

``client`` speaks the Foxglove WebSocket protocol; ``state`` keeps the latest
pose of each role (frames, end-effector, gripper) from the task's topics and
TF, decoded by the same registries that read recordings; ``feel`` tells a
push or a move of the arm from sensor noise; ``robot`` sends goals and
actions and waits for them. The core (``query/``) stays free of I/O: this
room hands it a :class:`~lira_cli.query.Scene` and answers.
"""

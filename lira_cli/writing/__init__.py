"""Writing recordings with the real writers (rosbags, mcap): for the simulator and the tests."""

"""From one recording to a demonstration: what it holds, which topic plays which role,
gripper events, and segments with what was observed at their ends."""

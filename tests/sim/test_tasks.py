"""Random scenes of the stacking task: every box where the Panda hand can grasp it."""

from __future__ import annotations

import itertools

import numpy as np

from lira_cli.sim.tasks import HAND_CLEARANCE, random_stacking


def test_random_scenes_keep_the_boxes_apart_and_a_free_place_free() -> None:
    rng = np.random.default_rng(5)
    free = (0.55, 0.2)
    for _ in range(50):
        layout = random_stacking(rng, free=free)
        xy = {name: pose[:2, 3] for name, pose in layout.items()}
        assert sorted(xy) == [f"box_{n}" for n in range(1, 7)]
        for a, b in itertools.combinations(xy, 2):
            assert np.linalg.norm(xy[a] - xy[b]) >= 0.12 - 1e-9
        # A box still to be grasped stands clear of the stacks built before it (the hand is
        # 20 cm across its fingers), and nothing stands near the free place.
        for grasped, stacks in (("box_3", ["box_2"]), ("box_5", ["box_2", "box_4"])):
            for stack in stacks:
                assert np.linalg.norm(xy[grasped] - xy[stack]) >= HAND_CLEARANCE - 1e-9
        assert all(np.linalg.norm(p - free) >= HAND_CLEARANCE - 1e-9 for p in xy.values())
        assert all(0.35 <= p[0] <= 0.60 and -0.25 <= p[1] <= 0.25 for p in xy.values())

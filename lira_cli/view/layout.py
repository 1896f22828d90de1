"""The layout that opens the view in Foxglove or Lichtblick with every lira topic shown.

Neither viewer shows a ``foxglove.SceneUpdate`` topic in its 3D panel until
the user switches it on (Lichtblick: ``SCENE_ENTITIES_DEFAULT_SETTINGS.visible
= false`` in ``panels/ThreeDeeRender/renderables/SceneEntities.ts``, inherited
from Foxglove Studio; Foxglove's 3D panel documents the same: a topic is drawn
once it is enabled), and both draw frame labels 0.2 m tall with the camera 20 m
from the origin. A layout is the one thing both read that sets those: a JSON
file in the format both import (Layouts, Import from file) and that
Lichtblick's Docker image takes as its default layout. This one has a 3D panel
with every lira topic visible, frame labels off (lira labels the objects
itself), small frame axes and a camera that frames the scene, beside a Log
panel with lira's lines.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry.transforms import FloatArray

#: The panel ids of the layout (the part after ``!`` is free).
THREE_D = "3D!lira"
LOG = "RosOut!lira"


def layout_path(mcap: Path) -> Path:
    """Where ``lira view`` writes the layout of ``mcap``: ``view.mcap`` -> ``view.layout.json``."""
    return mcap.with_name(f"{mcap.stem}.layout.json")


def camera(points: FloatArray) -> dict[str, Any]:
    """A camera looking down at 50 degrees onto the box around ``points`` (n x 3), from its side."""
    low, high = points.min(axis=0), points.max(axis=0)
    centre = (low + high) / 2
    extent = max(float(np.linalg.norm(high - low)), 0.2)
    return {
        "distance": round(1.2 * extent, 3),
        "perspective": True,
        "phi": 50.0,
        "thetaOffset": 200.0,
        "target": [0.0, 0.0, 0.0],
        "targetOffset": [round(float(v), 3) for v in centre],
        "targetOrientation": [0.0, 0.0, 0.0, 1.0],
        "fovy": 45.0,
        "near": 0.01,
        "far": 100.0,
    }


def layout(topics: dict[str, dict[str, Any]], base: str, points: FloatArray) -> dict[str, Any]:
    """The layout: the 3D panel's ``topics`` with their settings, the camera on ``points``."""
    three_d = {
        "cameraState": camera(points),
        "followMode": "follow-pose",
        "followTf": base,
        "scene": {
            "transforms": {
                "showLabel": False,
                "axisScale": 0.15,
                "lineWidth": 1,
                "lineColor": "#9e9e9e80",
            },
            "labelScaleFactor": 1.0,
        },
        "transforms": {},
        "topics": topics,
        "layers": {
            "grid": {
                "visible": True,
                "frameLocked": True,
                "label": "Grid",
                "instanceId": "grid",
                "layerId": "foxglove.Grid",
                "frameId": base,
                "size": 2,
                "divisions": 20,
                "lineWidth": 1,
                "color": "#248eff40",
                "position": [0, 0, 0],
                "rotation": [0, 0, 0],
                "order": 1,
            }
        },
    }
    log = {"searchTerms": [], "minLogLevel": 1, "topicToRender": "/lira/log"}
    return {
        "configById": {THREE_D: three_d, LOG: log},
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {"first": THREE_D, "second": LOG, "direction": "row", "splitPercentage": 72},
    }


def write_layout(content: dict[str, Any], path: Path) -> None:
    """Write the layout as JSON (``path`` is replaced; write to a temporary name first)."""
    path.write_text(json.dumps(content, indent=2) + "\n", encoding="utf-8")

"""``lira query``: resolve a task's goals in a new scene, asking the teacher where they are ambiguous."""

from __future__ import annotations

import dataclasses
import gc
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..errors import LiraError
from ..model.kinds import Feedback
from . import live as lv
from .options import (
    QUERY,
    STDOUT,
    TASK_FILE,
    VIEW,
    BaseOption,
    EeOption,
    FrameOption,
    NoRulesOption,
    Protocol,
    TaskArgument,
    check_numbers,
    given,
    grouping_option,
    role_spec,
)
from .output import note_line, said_before_start, warning_line
from .query_run import QueryRun

if TYPE_CHECKING:
    from ..query import QuerySettings


def query(
    task: TaskArgument = TASK_FILE,
    scene: Annotated[
        Path,
        typer.Option(
            "--scene",
            help="The new scene: a JSON scene file (schemas/scene.schema.json), a recording, or ws://HOST:PORT (a robot's foxglove_bridge: each frame's latest pose).",
            show_default=False,
        ),
    ] = ...,  # type: ignore[assignment]  # required: typer's spelling of no default
    feedback: Annotated[
        Feedback | None,
        typer.Option(
            help="How the teacher answers: {feedback_modes}. \\[default: {feedback}]",
            rich_help_panel=QUERY,
            show_default=False,
        ),
    ] = None,
    protocol: Annotated[
        Protocol,
        typer.Option(
            help="text: a prompt for people; jsonl: one JSON object per line for programs.",
            rich_help_panel=QUERY,
        ),
    ] = "text",
    grouping_distance: Annotated[
        float | None,
        grouping_option(
            "A group holds the goals within half this distance (m) of the goal executed for it.",
            QUERY,
        ),
    ] = None,
    grouping_angle: Annotated[
        float | None,
        typer.Option(
            help="Also require orientations within this angle (rad) to group goals.",
            rich_help_panel=QUERY,
            show_default=False,
        ),
    ] = None,
    move_tolerance: Annotated[
        float | None,
        typer.Option(
            help="A move must end this close (m) to a group's goal. Default: {move_factor} times the grouping distance.",
            rich_help_panel=QUERY,
            show_default=False,
        ),
    ] = None,
    at: Annotated[
        float | None,
        typer.Option(
            "--at",
            help="Scene recording: the frames' poses this many seconds in. Default: each frame's last pose.",
            show_default=False,
        ),
    ] = None,
    no_rules: NoRulesOption = False,
    ee: EeOption = None,
    frame: FrameOption = None,
    base: BaseOption = None,
    no_map: Annotated[
        bool, typer.Option("--no-map", help="Do not draw the top-down map in the text prompt.")
    ] = False,
    out: Annotated[
        Path | None,
        typer.Option(
            "--out", help="Write the updated task here instead of over TASK.", show_default=False
        ),
    ] = None,
    dry_run: Annotated[
        bool, typer.Option("--dry-run", help="Ask, but write no task file.")
    ] = False,
    plan: Annotated[
        Path | None,
        typer.Option(
            "--plan",
            help="Write the resolved plan (goal, action, frames per segment) as JSON.",
            show_default=False,
        ),
    ] = None,
    view: Annotated[
        bool,
        typer.Option(
            "--view",
            help='Serve the scene, the groups and the proposed goal to Foxglove over WebSocket while asking (needs pip install "lira-cli\\[view]").',
            rich_help_panel=VIEW,
        ),
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force",
            help="Replace an --out file that holds the teacher's answers or is not a task, and a --plan file that is not a plan.",
        ),
    ] = False,
    view_port: Annotated[
        int,
        typer.Option(
            "--view-port", help="Port of the --view server.", rich_help_panel=VIEW, min=1, max=65535
        ),
    ] = 8765,
    view_linger: Annotated[
        float | None,
        typer.Option(
            "--view-linger",
            help="After the query, serve the final state this many seconds. Default: while a viewer is connected; 0: stop at once.",
            rich_help_panel=VIEW,
            min=0,
            show_default=False,
        ),
    ] = None,
    robot: lv.RobotOption = None,
    execute: lv.ExecuteOption = False,
    goal_topic: lv.GoalTopicOption = None,
    action_topic: lv.ActionTopicOption = None,
    wait: lv.WaitOption = None,
    motion_timeout: lv.MotionTimeoutOption = None,
    event_timeout: lv.EventTimeoutOption = None,
    workspace_margin: lv.WorkspaceMarginOption = None,
    approach: lv.ApproachOption = None,
    compliance: lv.ComplianceOption = None,
    push_distance: lv.PushDistanceOption = None,
    push_force: lv.PushForceOption = None,
    push_time: lv.PushTimeOption = None,
    reach_tolerance: lv.ReachToleranceOption = None,
    move_rest: lv.MoveRestOption = None,
    answer_wait: lv.AnswerWaitOption = None,
) -> None:
    """Resolve the task's goals in a new scene, asking the teacher where they are ambiguous."""
    flags = lv.LiveFlags(
        robot=robot, execute=execute, goal_topic=goal_topic, action_topic=action_topic,
        wait=wait, motion_timeout=motion_timeout, event_timeout=event_timeout,
        workspace_margin=workspace_margin, approach=approach, compliance=compliance,
        push_distance=push_distance, push_force=push_force, push_time=push_time,
        reach_tolerance=reach_tolerance, move_rest=move_rest, answer_wait=answer_wait,
    )  # fmt: skip
    run = QueryRun(
        task, scene, at, role_spec(ee, None, frame, base), protocol, not no_map,
        out, dry_run, plan, view, view_port, force, view_linger,
    )  # fmt: skip
    try:
        from ..query import QuerySettings

        run = dataclasses.replace(run, live=lv.live_run(scene, flags))
        check_numbers(
            positive={
                "--grouping-distance": grouping_distance,
                "--grouping-angle": grouping_angle,
                "--move-tolerance": move_tolerance,
            },
            non_negative={"--at": at},
        )
        settings = QuerySettings(
            **given(
                grouping_distance=grouping_distance,
                grouping_angle=grouping_angle,
                feedback=feedback,
                move_tolerance=move_tolerance,
            ),
            rules=not no_rules,
        )
        run.check()
        _run(run, settings)
    except LiraError as err:
        if protocol == "jsonl" and err.is_failure and not err.reported:
            said_before_start(err)  # a program still sees the error and the end
        raise


def _run(run: QueryRun, settings: QuerySettings) -> None:
    """Lock the file the query writes (``query_lock``), load the task and the scene, and run
    the session through its front end."""
    from ..model import load_model
    from ..model.files import query_lock
    from ..query import Session, load_scene
    from .frontends import Viewing, asking_front, stdin_stdout
    from .querying import FrontEnd, Outputs, run_query

    with query_lock(run.task, run.out, dry_run=run.dry_run):
        model = load_model(run.task)
        gc.freeze()  # the task lives as long as the query: no collection walks it (see run_query)
        connected = lv.live_scene(run.live, run.at, model, run.spec)
        the_scene = (
            connected.scene
            if connected
            else load_scene(run.scene, run.spec, run.at, model.parameters.max_gap)
        )
        for note in the_scene.notes:
            warning_line(note)
        robot = bool(connected and connected.on_robot)
        rules = settings.rules and not robot
        session = Session(model, the_scene, dataclasses.replace(settings, rules=rules), live=robot)
        stdin, stdout = stdin_stdout()
        if STDOUT in (run.out, run.plan):  # stdout carries the task or the plan: the prompt moves
            stdout = sys.stderr
        front: FrontEnd = asking_front(run.protocol, stdin, stdout, run.show_map)
        if connected is not None:
            front = lv.robotic(front, connected, model, settings.feedback)
        outputs = Outputs(
            run.task, run.out, run.dry_run, run.plan, len(model.history),
            progress_before=list(model.progress),
        )  # fmt: skip
        if run.view:
            from ..view.live import LiveView

            live = LiveView(run.view_port, model.base_frame, warning_line)
            note_line(
                f"view: open {live.address} in Foxglove or Lichtblick (Open connection, Foxglove WebSocket; the layout lira view writes shows every topic)"
            )
            front = Viewing(front, live, settings.group_radius, run.view_linger)
        try:
            run_query(session, front, outputs)
        except LiraError as err:
            err.reported = True  # the front end has said it
            raise

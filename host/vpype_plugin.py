"""The ``omnipen`` vpype command: draw vpype's current document with the robot or the emulator.

Installed with ``pip install 'omnipen[vpype]'``; vpype finds it through the entry point group
``vpype.plugins``.  Example::

    vpype read art.svg linemerge linesort omnipen --port emu --speed max --out DIR

writes the same outputs as ``omnipen draw`` (plan.svg, drawn.png, error.png, report.json,
trace.npz for the emulator).  vpype works in CSS pixels (1/96 in): coordinates are converted
to mm with the exact factor 25.4 / 96.  Every layer is drawn, in layer-id order, with one pen.
When the document has a page size (``read`` takes it from the SVG) the art keeps its size and
the page's top-left corner lies on the drawing area's top-left corner, as for an SVG INPUT of
``omnipen draw``; without one, or with ``--fit``, it is fitted into the drawing area.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
import numpy as np
import vpype as vp
import vpype_cli

from host.planner.svginput import MM_PER_PX, VectorArt, polyline_art


def document_art(document: vp.Document) -> VectorArt:
    """Every line of every layer (px, y down) as VectorArt in mm, y down."""
    lines = []
    for layer_id in sorted(document.layers):
        for line in document.layers[layer_id]:
            c = np.asarray(line, np.complex128)
            lines.append(np.column_stack([c.real, c.imag]) * MM_PER_PX)
    page = document.page_size
    page_mm = None if page is None else (page[0] * MM_PER_PX, page[1] * MM_PER_PX)
    return polyline_art(lines, page_mm, "vpype document")


@click.command()
@click.option("--port", default="emu", help="'emu' (start the emulator), a device or pyserial URL")
@click.option("--out", type=click.Path(path_type=Path), default=Path("omnipen-out/vpype"))
@click.option("--speed", default="1", help="emulator virtual time speed: N or max")
@click.option("--faults", default="", help="emulator link faults, e.g. flip=0.01")
@click.option("--seed", type=int, default=0, help="emulator fault seed")
@click.option("--plant", default="realistic", help="emulator plant: ideal, realistic or FILE.toml")
@click.option("--plant-seed", type=int, default=0, help="emulator plant seed")
@click.option("--fit", is_flag=True, help="fit into the drawing area even with a page size")
@click.option("--width-mm", type=float, help="drawing area width (default 150)")
@click.option("--height-mm", type=float, help="drawing area height (default 120)")
@click.option("--margin-mm", type=float, help="margin when fitting (default 5)")
@click.option("--pen-speed", type=float, help="pen-down speed, mm/s (default 20)")
@click.option("--no-progress", is_flag=True, help="no progress bar")
@vpype_cli.global_processor
def omnipen(document: vp.Document, **options: Any) -> vp.Document:
    """Draw the document with the omnipen robot (or its emulator), as `omnipen draw` does."""
    import dataclasses

    from host.client.drawing import DrawRequest
    from host.commands.draw import check_port_options, execute, print_plan
    from host.planner.config import PlanConfig
    from host.planner.svginput import plan_art
    from protocol.errors import OmnipenError

    if document.is_empty():
        raise click.ClickException("omnipen: the document is empty: nothing to draw")
    names = {"width_mm": "width_mm", "height_mm": "height_mm", "margin_mm": "margin_mm"}
    changes = {field: options[key] for key, field in names.items() if options[key] is not None}
    if options["pen_speed"] is not None:
        changes["max_speed_mm_s"] = options["pen_speed"]
    try:
        check_port_options(
            options["port"],
            options["speed"],
            options["faults"],
            options["plant"],
            options["plant_seed"],
        )
        config = dataclasses.replace(PlanConfig(), **changes)
        plan = plan_art(document_art(document), config, fit=options["fit"])
        print_plan(plan, options["port"], options["speed"])
        request = DrawRequest(
            plan=plan,
            port=options["port"],
            out_dir=options["out"],
            input_name="vpype document",
            speed=options["speed"],
            faults=options["faults"],
            seed=options["seed"],
            plant=options["plant"],
            plant_seed=options["plant_seed"],
            progress=not options["no_progress"],
        )
        code = execute(request, "vpype omnipen")
    except OmnipenError as err:
        raise click.ClickException(f"omnipen: {err}") from err
    if code != 0:
        raise click.ClickException("omnipen: the drawing did not complete")
    return document

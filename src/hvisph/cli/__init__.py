"""The ``hvisph`` command line: a typer app whose commands are thin wrappers over library functions.

Each command group lives in its own module of this package and exposes ``register(app)``; this module
only assembles them, so adding a command never touches another command's file.
"""

from __future__ import annotations

import importlib
import sys

import typer

from hvisph import kernel_warmup

app = typer.Typer(
    name="hvisph",
    help="Hypervelocity-impact SPH/FE hydrocode and shielding study toolkit.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)


@app.callback()
def _root() -> None:
    """Hypervelocity-impact SPH/FE hydrocode and shielding study toolkit."""


#: command modules, each with a ``register(app)`` function
COMMAND_MODULES = ("spc", "direct", "payload", "materials", "ble", "ballistic", "studies", "compare", "shots")

for _name in COMMAND_MODULES:
    importlib.import_module(f"hvisph.cli.{_name}").register(app)


#: the commands that run a simulation: on a cold kernel cache they start the compile helper
#: (:mod:`hvisph.kernel_warmup`)
RUN_COMMANDS = ("spc", "direct", "whipple")


def main() -> None:
    """Console-script entry point."""
    if sys.argv[1:2] and sys.argv[1] in RUN_COMMANDS:
        kernel_warmup.start_if_cold()
    app()

"""The ``foamshear`` command line.  Each area registers its own sub-application here; the
conventions every command follows (options, errors, interrupts, output safety) are in
`foamshear.cli._common`."""

from __future__ import annotations

from foamshear.cli import _start

_start.install()  # before anything heavy: a Ctrl-C while importing ends quietly

from foamshear.cli._common import main as _main  # noqa: E402
from foamshear.cli._common import new_app  # noqa: E402
from foamshear.cli._common import root as _root  # noqa: E402

app = new_app(help="Rheology of 2D model foams under oscillatory planar shear.")
app.callback()(_root)

# --- registration of the areas (one line each) ---
from foamshear.cli import engine as _engine  # noqa: E402

app.command("pack")(_engine.pack)
app.add_typer(_engine.run_app, name="run")
app.command("demo")(_engine.demo)
from foamshear.cli import experiment as _experiment  # noqa: E402

app.add_typer(_experiment.app, name="experiment")
from foamshear.cli import analyze as _analyze  # noqa: E402
from foamshear.cli import theory as _theory  # noqa: E402

app.add_typer(_theory.app, name="theory")
app.command("analyze")(_analyze.analyze)
from foamshear.cli import linear as _linear  # noqa: E402

app.command("linear")(_linear.linear)
from foamshear.cli import reproduce as _reproduce  # noqa: E402
from foamshear.cli import sweep as _sweep  # noqa: E402

app.add_typer(_sweep.app, name="sweep")
app.command("reproduce")(_reproduce.reproduce)
from foamshear.cli import study as _study  # noqa: E402

app.add_typer(_study.app, name="study")
from foamshear.cli import quasistatic as _quasistatic  # noqa: E402

_engine.run_app.command("quasistatic")(_quasistatic.run_quasistatic)
_start.restore()  # importing the command line as a library leaves the signals alone


def main() -> None:
    """Entry point of the console script."""
    _start.install()  # until the command's own handlers take over
    try:
        _main(app)
    finally:
        _start.restore()

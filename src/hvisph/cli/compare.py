"""``hvisph compare A B``: are two ensembles' crater depths different? Welch's t-test on two ``hvisph
ensemble`` study folders (:func:`hvisph.studies.ensemble.compare_ensembles`), or, with ``--paired``, the
seed-by-seed differences of two ensembles of the same projectile lattices
(:func:`~hvisph.studies.ensemble.paired_difference`)."""

from __future__ import annotations

import json
from pathlib import Path

import typer


def register(app: typer.Typer) -> None:
    app.command("compare")(compare)


def _member_depths(path: Path) -> dict[int, float]:
    """Crater depth (mm) by seed of the members of an ensemble study folder (or its ensemble.json) that
    gave one; exits with code 2 naming the path when it is not an ensemble study."""
    from hvisph.studies.ensemble import depths_by_seed

    file = path / "ensemble.json" if path.is_dir() else path
    try:
        summary = json.loads(file.read_text())
        runs = summary["runs"] if summary.get("study") == "ensemble" else None
    except (OSError, ValueError, KeyError, AttributeError):
        runs = None
    if runs is None:
        typer.echo(f"error: {str(path)!r} is not an ensemble study (a folder with the ensemble.json of "
                   "hvisph ensemble)", err=True)
        raise typer.Exit(2)
    return depths_by_seed([row["seed"] for row in runs], runs)


def compare(
    first: Path = typer.Argument(..., metavar="A", help="ensemble study folder (hvisph ensemble --out)"),
    second: Path = typer.Argument(..., metavar="B", help="the ensemble it is compared with"),
    paired: bool = typer.Option(False, help="pair the members by seed (the same projectile lattices in two "
                                            "models, e.g. two wall sizes); default: Welch's test"),
    as_json: bool = typer.Option(False, "--json", help="print the comparison as JSON"),
) -> None:
    """Difference of two ensembles' mean crater depths (A - B), its standard error and significance."""
    from hvisph.studies.ensemble import compare_ensembles, paired_difference, sample_statistics

    a, b = _member_depths(first), _member_depths(second)
    try:
        stats = {"A": sample_statistics(list(a.values())), "B": sample_statistics(list(b.values()))}
        if paired:
            result = {"test": "paired", **paired_difference(a, b)}
        else:
            welch = compare_ensembles(list(a.values()), list(b.values()))
            result = {"test": "welch", "mean": welch.pop("difference"), **welch}
    except ValueError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2)
    out = {"A": str(first), "B": str(second), "depth_mm": stats, "ratio": stats["A"]["mean"] / stats["B"]["mean"],
           "difference_mm": result}
    if as_json:
        typer.echo(json.dumps(out))
        return
    for key in ("A", "B"):
        s = stats[key]
        typer.echo(f"{key}: {out[key]}: {s['n']} members, mean {s['mean']:.3f} mm, standard error "
                   f"{s['standard_error']:.3f} mm")
    test = (f"paired by seed over {result['n']} seeds" if paired else
            f"Welch's test: t = {result['t']:.2f}, {result['dof']:.1f} dof, two-sided p = {result['p_two_sided']:.3g}")
    typer.echo(f"A - B = {result['mean']:+.3f} +- {result['standard_error']:.3f} mm ({test}); "
               f"A / B = {out['ratio']:.3f}")
